"""The run id rules (docs/bus.md, *Run id*): every run has a nonzero nonce that the plant stamps on
SIM_CLOCK and the participants carry back on SIM_ACK, AUV_THRUSTER_CMD and AUV_REFERENCE. A
message of another run id, or untagged (0: a sender that does not carry the run id), is no
message of the run. Pure (no LCM).
"""
from __future__ import annotations

RUN_ID_ENV = "AUVSIM_RUN_ID"   # the run id the launcher gives every process it starts
RUN_ID_MAX = 2**63 - 1         # run ids are positive int64 (the launcher draws 63 random bits)


def run_id_accepted(own: int, run_id: int) -> bool:
    """Whether a message stamped `run_id` belongs to the run of id `own` (0: not known yet, when any
    tagged message is taken provisionally). An untagged (0) message is never the run's."""
    return run_id != 0 and (own == 0 or run_id == own)
