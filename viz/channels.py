"""The channels a recording is made of (live and from a log), in one place that imports no Rerun:
the live recorder subscribes them before Rerun has been imported."""
from __future__ import annotations

RECORDED_CHANNELS = ("AUV_STATE", "AUV_NAV", "AUV_THRUSTER_STATE", "AUV_THRUSTER_CMD", "AUV_REFERENCE",
                     "AUV_AUTOPILOT_STATUS", "AUV_MISSION_PLAN", "AUV_MISSION_STATUS", "AUV_POI_DETECTION")
