"""The command-valued output law (`autopilot.output: command`, the thesis's PID, sec. 3.4.2): a
DOF's PID output is the normalized command (servo degrees / 90) of the thrusters acting in that
DOF, sent without inverting their thrust curves; commands of several DOFs add up and are scaled
down together beyond 1; the integrators do not wind up against that limit."""

import math
from pathlib import Path

import pytest
import yaml

from autopilot.config import autopilot_config
from auvbus.configfile import ConfigFile
from auvsim.launcher.configs import autopilot_section_json
from autopilot.core.allocation import Allocator, CommandMixer, Thruster
from autopilot.core.autopilot import Autopilot, AutopilotConfig, DofControl
from auvbus.contract import Mode
from auvbus.values import Nav, Reference
from autopilot.core.pid import PidGains
from autopilot.core.reference_models import ReferenceModelSpec
from auvsim.schema import Autopilot as AutopilotSection

REPO = Path(__file__).resolve().parents[2]
SURGE, SWAY, HEAVE, YAW = range(4)
STEP = ReferenceModelSpec("step")
LEVER_M = 0.5  # case_study.yaml: the pairs 0.5 m fore and aft of the CG


def case_study_thrusters(model: str = "tsl_100mm") -> list[dict]:
    vehicle = yaml.safe_load((REPO / "vehicles" / "case_study.yaml").read_text())
    sites = []
    for name, spec in vehicle["thrusters"].items():
        chosen = spec["model"] if name == "stern" else model
        sites.append({"name": name, **vehicle["thruster_models"][chosen], **spec, "model": chosen})
    return sites


def command_config(**gains: PidGains) -> AutopilotConfig:
    idle = PidGains(kp=0.0, output_min=-1.0, output_max=1.0)
    dof = {name: DofControl(gains.get(name, idle), STEP) for name in ("surge", "sway", "heave", "yaw", "surge_speed")}
    return AutopilotConfig(**dof, output="command")


def hold(east_m: float = 0.0, heading_rad: float = 0.0, sway: bool = True, yaw: bool = False) -> Reference:
    return Reference(Mode.HOLD_POSE, pose_ned_m=(0.0, east_m, 0.0), heading_rad=heading_rad,
                     enable_surge=False, enable_sway=sway, enable_heave=False, enable_yaw=yaw)


def test_each_dof_drives_its_own_thrusters_with_the_command_itself():
    """Shares on the case-study vehicle: +1 for the stern in surge, +1 for both of the sway pair
    and of the vertical pair, +1 / -1 (fore / aft) of the sway pair in yaw (N = l (T_fore - T_aft)),
    and nothing for any other thruster."""
    thrusters = [Thruster.from_dict(t) for t in case_study_thrusters()]
    mixer = CommandMixer(Allocator(thrusters))
    names = [t.name for t in thrusters]
    expected = {
        SURGE: {"stern": 1.0},
        SWAY: {"sway_fore": 1.0, "sway_aft": 1.0},
        HEAVE: {"heave_fore": 1.0, "heave_aft": 1.0},
        YAW: {"sway_fore": 1.0, "sway_aft": -1.0},
    }
    for dof, shares in expected.items():
        assert dict(zip(names, mixer.shares[dof])) == pytest.approx({n: shares.get(n, 0.0) for n in names},
                                                                    abs=1e-12), dof


def test_the_command_is_not_inverted_through_the_thrust_curve():
    """P only, 1 m of sway error, P = 30 servo deg per m (kp = 30/90 per m): both sway thrusters get
    the command 1/3 and, on a quadratic curve, give 56 N (1/3)^2 = 6.22 N each (sec. 3.4.2: the
    servo angle goes to the thruster as it is); the force law would have asked for a force and
    inverted the curve instead."""
    quadratic = [dict(t, curve="quadratic") if t["name"] != "stern" else t for t in case_study_thrusters()]
    autopilot = Autopilot(command_config(sway=PidGains(kp=30.0 / 90.0, output_min=-1.0, output_max=1.0)), quadratic)
    out = autopilot.step(0.0, Nav(time_s=0.0), hold(east_m=1.0))
    assert out.commands["sway_fore"] == pytest.approx(1.0 / 3.0, abs=1e-15)
    assert out.commands["sway_aft"] == pytest.approx(1.0 / 3.0, abs=1e-15)
    assert {out.commands[n] for n in ("stern", "heave_fore", "heave_aft")} == {0.0}
    thrust = dict(zip(autopilot.thruster_names, out.allocation.thrust_n))
    assert thrust["sway_fore"] == pytest.approx(56.0 / 9.0, rel=1e-12)
    assert out.allocation.achieved_wrench[1] == pytest.approx(2.0 * 56.0 / 9.0, rel=1e-12)
    assert out.dofs[SWAY].demand == pytest.approx(1.0 / 3.0, abs=1e-15)  # the status carries the command
    assert not out.dofs[SWAY].saturated


def test_a_demand_beyond_one_is_limited_to_the_full_command():
    """P = 70 servo deg per m and 3 m of error is 233 deg asked of a 90 deg servo: the PID's output
    is held at the command limit 1 (full thrust, 12 N on the 50 mm pair), flagged nowhere else,
    since the thrusters deliver what the limited command asks."""
    autopilot = Autopilot(command_config(sway=PidGains(kp=70.0 / 90.0, output_min=-1.0, output_max=1.0)),
                          case_study_thrusters("tsl_50mm"))
    out = autopilot.step(0.0, Nav(time_s=0.0), hold(east_m=-3.0))
    assert out.commands["sway_fore"] == out.commands["sway_aft"] == -1.0
    assert out.dofs[SWAY].demand == -1.0
    assert dict(zip(autopilot.thruster_names, out.allocation.thrust_n))["sway_fore"] == pytest.approx(-12.0)


def test_commands_of_two_dofs_that_exceed_one_together_are_scaled_down_together():
    """Sway and yaw on the one horizontal pair: fore gets sway + yaw, aft sway - yaw. With yaw
    kp 0.9 /rad at 1 rad of heading error and the sway demand on top, fore would exceed 1: both
    commands are scaled by 1 / (sway + yaw), so the pair keeps the ratio the two DOFs asked for,
    and both DOFs are flagged saturated with that fraction delivered."""
    config = command_config(sway=PidGains(kp=0.8, output_min=-1.0, output_max=1.0),
                            yaw=PidGains(kp=0.9, output_min=-1.0, output_max=1.0))
    autopilot = Autopilot(config, case_study_thrusters())
    out = autopilot.step(0.0, Nav(time_s=0.0), hold(east_m=1.0, heading_rad=1.0, yaw=True))
    sway, yaw = out.dofs[SWAY].demand, out.dofs[YAW].demand
    assert yaw == pytest.approx(0.9, abs=1e-15) and 0.1 < sway < 1.0  # the sway error is in the target's axes
    assert out.commands["sway_fore"] == pytest.approx(1.0, abs=1e-15)
    assert out.commands["sway_aft"] == pytest.approx((sway - yaw) / (sway + yaw), abs=1e-15)
    assert out.allocation.scale == pytest.approx(1.0 / (sway + yaw), abs=1e-15)
    assert out.dofs[SWAY].saturated and out.dofs[YAW].saturated
    assert {out.commands[n] for n in ("stern", "heave_fore", "heave_aft")} == {0.0}


def test_the_integrator_does_not_wind_up_against_the_command_limit_of_one():
    """PI, ki 0.5 /(m s), kp 0.5 /m, 4 m of error for 20 s: P alone asks 2, beyond the limit 1, so
    conditional integration keeps the integrator where it was (0: it never had room to grow). When
    the error reverses to -0.5 m, the command turns at once to kp * e + 0 = -0.25, instead of
    staying at +1 for the ~76 s an unclamped integrator (0.5 * 4 * 20 = 40) would take to unwind."""
    gains = PidGains(kp=0.5, ki=0.5, output_min=-1.0, output_max=1.0)
    autopilot = Autopilot(command_config(sway=gains), case_study_thrusters())
    dt_s = 0.05
    for k in range(400):
        out = autopilot.step(k * dt_s, Nav(time_s=k * dt_s), hold(east_m=4.0))
        assert out.commands["sway_fore"] == 1.0
    time_s = 400 * dt_s
    out = autopilot.step(time_s, Nav(time_s=time_s), hold(east_m=-0.5))
    assert out.commands["sway_fore"] == pytest.approx(-0.25, abs=1e-12)


def test_the_integrator_does_not_wind_up_when_the_shared_pair_scales_its_command_down():
    """Sway PI at 0.6 (inside its own limit) and yaw P at 0.9 share the horizontal pair: the fore
    thruster would need 1.5, so sway gets 0.6 / 1.5 of what it asked. The anti-windup sees the
    shortfall the scaling made (track_applied) and undoes each integration step that pushed into
    it, so the integrator stays where it began while the pair is scaled."""
    sway = PidGains(kp=0.3, ki=0.2, output_min=-1.0, output_max=1.0)
    yaw = PidGains(kp=0.9, output_min=-1.0, output_max=1.0)
    autopilot = Autopilot(command_config(sway=sway, yaw=yaw), case_study_thrusters())
    sway_pid = autopilot._position_pids[SWAY]
    for k in range(200):
        out = autopilot.step(k * 0.05, Nav(time_s=k * 0.05), hold(east_m=2.0, heading_rad=1.0, yaw=True))
        assert out.allocation.scale < 1.0 and out.dofs[SWAY].saturated
    assert sway_pid.integral == pytest.approx(0.0, abs=1e-12)


def _core_config(section: AutopilotSection) -> AutopilotConfig:
    """The scenario section as the autopilot gets it: translated to autopilot.json, then read."""
    return autopilot_config(ConfigFile(autopilot_section_json(section, []), "autopilot.json")).core


def test_output_command_needs_limits_within_one_and_the_scenario_section_gives_them():
    with pytest.raises(ValueError, match="within \\[-1, 1\\]"):
        command_config(sway=PidGains(kp=1.0))  # unlimited: a force's limits, not a command's
    section = AutopilotSection.model_validate({"output": "command", "dofs": {"sway": {"kp": 0.5},
                                                                               "yaw": {"kp": 1.0, "max_demand": 0.4}}})
    config = _core_config(section)
    assert config.output == "command"
    assert (config.sway.gains.output_min, config.sway.gains.output_max) == (-1.0, 1.0)
    assert (config.yaw.gains.output_min, config.yaw.gains.output_max) == (-0.4, 0.4)
    force = _core_config(AutopilotSection.model_validate({"dofs": {"sway": {"kp": 37.33}}}))
    assert force.output == "force" and force.sway.gains.output_max == math.inf


def test_the_scenario_refuses_a_command_demand_limit_above_one():
    with pytest.raises(ValueError, match="normalized command: expected at most 1, got 20"):
        AutopilotSection.model_validate({"output": "command", "dofs": {"sway": {"kp": 0.5, "max_demand": 20.0}}})
    with pytest.raises(ValueError, match="force"):
        AutopilotSection.model_validate({"output": "thrust"})
