"""open_loop: replays a thruster-command schedule on the bus in lockstep (thesis sec. 3.8, 4.3.1)."""
