"""Channel names, the default LCM URL and `BusConfig`, the bus part of every process's config.

The default URL is defined once, in lcmtypes/default_lcm_url.txt: CMake reads it (file(STRINGS))
into the C++ programs' AUVSIM_DEFAULT_LCM_URL, and this module reads it at import. Pure (no LCM).
"""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

# TTL 0: nothing leaves the host. A 4 MiB receive buffer absorbs bursts outside lockstep (the
# kernel caps it at net.core.rmem_max).
DEFAULT_LCM_URL_FILE = Path(__file__).resolve().parents[1] / "lcmtypes" / "default_lcm_url.txt"
DEFAULT_LCM_URL = DEFAULT_LCM_URL_FILE.read_text().strip()

# Channel names (fixed per type; a run may prefix them all).
SIM_CLOCK = "SIM_CLOCK"
SIM_ACK = "SIM_ACK"
AUV_STATE = "AUV_STATE"
AUV_NAV = "AUV_NAV"
AUV_THRUSTER_CMD = "AUV_THRUSTER_CMD"
AUV_THRUSTER_STATE = "AUV_THRUSTER_STATE"
AUV_REFERENCE = "AUV_REFERENCE"
AUV_AUTOPILOT_STATUS = "AUV_AUTOPILOT_STATUS"
AUV_MISSION_PLAN = "AUV_MISSION_PLAN"
AUV_MISSION_STATUS = "AUV_MISSION_STATUS"
AUV_POI_DETECTION = "AUV_POI_DETECTION"
AUV_HEARTBEAT = "AUV_HEARTBEAT"
AUVSIM_RUN = "AUVSIM_RUN"


@dataclass
class BusConfig:
    """The bus part of every process's config."""
    lcm_url: str = DEFAULT_LCM_URL
    channel_prefix: str = ""
    tick_on: str = "sim_clock"  # "sim_clock" (the plant's SIM_CLOCK) or "nav" (each new AUV_NAV)
    run_id: int = 0  # the run's id; 0: not known yet (adopted from the first AUVSIM_RUN or SIM_CLOCK)

    def channel(self, name: str) -> str:
        return self.channel_prefix + name
