"""Autopilot process of auvsim: navigation and references in, thruster commands out."""
