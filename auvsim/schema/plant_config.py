"""The plant's config (plant_config.json in a run folder): a resolved scenario serialised in SI
units (angles in radians), thruster models merged into their sites, as the plant reads it."""
from __future__ import annotations

import math
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from auvsim.schema.scenario import ResolvedScenario


def plant_config_json(resolved: ResolvedScenario) -> dict:
    """The resolved plant config (JSON) the plant reads: SI units, thruster models merged."""
    s, v = resolved.scenario, resolved.vehicle
    vehicle = v.model_dump(mode="json", exclude={"thruster_models", "thrusters", "description"})
    vehicle["thrusters"] = [t.as_plant_dict() for t in resolved.thrusters]
    return {
        "vehicle": vehicle,
        "environment": s.environment.plant_si(),
        "initial_state": {
            "position_ned_m": list(s.initial_state.position_ned_m),
            "rpy_rad": [math.radians(a) for a in s.initial_state.rpy_deg],
            "velocity_body_m_s": list(s.initial_state.velocity_body_m_s),
            "angular_velocity_body_rad_s": list(s.initial_state.angular_velocity_body_rad_s),
        },
        "sensors": {name: getattr(s.sensors, name).si() for name in type(s.sensors).model_fields},
        "physics": {"timestep_s": s.clock.physics_timestep_s, "integrator": s.clock.integrator},
        "clock": {"mode": s.clock.mode, "control_period_s": s.clock.control_period_s,
                  "realtime_factor": s.clock.realtime_factor, "ack_timeout_s": s.clock.ack_timeout_s,
                  "keep_cpu_awake": s.clock.keep_cpu_awake},
        "duration_s": s.duration_s,
        "watchdog_timeout_s": s.watchdog_timeout_s,
        "seed": s.seed,
    }
