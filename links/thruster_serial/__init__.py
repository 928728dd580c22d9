"""Thruster serial bridge (`python -m links.thruster_serial`); see __main__ for the line format."""
