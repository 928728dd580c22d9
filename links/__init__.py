"""Real-vehicle links: processes that stand in for the plant on the bus (SPEC sec. 2, job 3).

- `links.thruster_serial`: AUV_THRUSTER_CMD -> servo angle lines on a serial port (the thesis's
  "Arduino communicator", sec. 4.2.2); pure core in `links.servo`.
- `links.nav_udp`: UDP navigation datagrams -> AUV_NAV (the thesis's "Gavia link"); pure core in
  `links.nav_datagram`.
Formats and usage: links/README.md.
"""
