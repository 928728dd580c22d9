"""Navigation UDP bridge (`python -m links.nav_udp`); see links.nav_datagram for the datagram format."""
