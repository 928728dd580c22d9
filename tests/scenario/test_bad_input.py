"""Bad scenario files are rejected before anything starts: exit status 2, the file and the field
path on stderr, no run folder.

The cases run in this process (`cli` below calls auvsim.cli.main, what the `auvsim` command runs,
and captures its output), so they are unit tests: a case the checks let through would go on to
start a run, which the unit lane's guard refuses (tests/conftest.py). A handful of them go through
the real command in a process of its own, under a memory and a wall limit, in
test_bad_input_cli.py."""
from __future__ import annotations

import contextlib
import io
import math
import os
from dataclasses import dataclass
from pathlib import Path

import pytest

from auvsim.cli import main as auvsim_main
from auvsim.schema import ScenarioError, load_scenario
from conftest import REPO, VEHICLE_FILE, auvsim_command, scenario, shipped

pytestmark = pytest.mark.unit


@dataclass(frozen=True)
class CliResult:
    """What `auvsim ARGS` would give: its exit status and what it wrote."""
    returncode: int
    stdout: str
    stderr: str


def cli(*args) -> CliResult:
    """`auvsim ARGS` in this process: the `auvsim` command is `sys.exit(auvsim.cli.main())`, so
    main's return value (or the status argparse exits with) is the command's exit status."""
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        try:
            code = auvsim_main([str(a) for a in args])
        except SystemExit as e:
            code = e.code if isinstance(e.code, int) else 1
    return CliResult(code, out.getvalue(), err.getvalue())


def run_args(runner, path: Path) -> list[str]:
    """The arguments of ScenarioRunner.argv (`auvsim run PATH --runs-dir ...`) without the command."""
    return runner.argv(path)[len(auvsim_command()):]


def good() -> dict:
    return scenario("bad_input", 1.0, commands={"sway_fore": 0.5, "sway_aft": 0.5})


def good_closed_loop() -> dict:
    """The same vehicle under the autopilot, one scripted reference: 0.5 m to starboard."""
    s = scenario("bad_input_closed_loop", 1.0, autopilot={"dofs": {"sway": {"kp": 20.0, "kd": 10.0}}},
                 references=[{"t_s": 0.0, "mode": "hold_pose", "pose_ned_m": [0.0, 0.5, 5.0]}])
    s["processes"] = {"commander": "autopilot", "references": "scripted_references"}
    return s


def _track_line(**fields) -> dict:
    return {"t_s": 0.0, "mode": "track_line", "line_start_ned_m": [0.0, 0.0, 5.0], "line_end_ned_m": [10.0, 2.0, 5.0],
            "speed_m_s": 0.3, **fields}


def _unknown_key(s):
    s["clock"]["control_perod_s"] = 0.05


def _missing_duration(s):
    del s["duration_s"]


def _negative_mass(s):
    s["vehicle"]["overrides"]["mass_kg"] = -63.0


def _zero_duration(s):
    s["duration_s"] = 0


def _negative_duration(s):
    s["duration_s"] = -5.0


def _unknown_thruster(s):
    s["open_loop"]["schedule"][0]["commands"]["bow_thruster"] = 0.5


def _period_not_a_multiple(s):
    s["clock"]["control_period_s"] = 0.0125  # physics_timestep_s is 0.005


def _wrong_type_nested(s):
    s["initial_state"]["position_ned_m"] = [0.0, 0.0, "deep"]


def _wrong_type(s):
    s["duration_s"] = "ten seconds"


def _quoted_number(s):
    s["duration_s"] = "1.0"  # YAML: duration_s: "1.0"


def _quoted_number_in_a_vector(s):
    s["initial_state"]["position_ned_m"] = [0.0, "1", 5.0]


def _yes_for_a_boolean(s):
    s["sensors"] = {"position": {"enabled": "no"}}  # YAML: enabled: "no" (quoted)


def _number_for_a_boolean(s):
    s["sensors"] = {"position": {"enabled": 0}}


def _boolean_for_a_number(s):
    s["open_loop"]["schedule"][0]["commands"]["sway_fore"] = True


def _keep_cpu_awake_in_lockstep(s):
    s["clock"]["keep_cpu_awake"] = False  # the clock is lockstep, which never sleeps between ticks


def _controlled_dof_without_its_sensor(s):
    _closed_loop(s)  # sway held by the autopilot (kp 20 N/m) ...
    s["sensors"] = {"position": {"enabled": False}}  # ... on a vehicle without a position fix


def _command_out_of_range(s):
    s["open_loop"]["schedule"][0]["commands"]["sway_fore"] = 1.5


def _nav_ticks_in_lockstep(s):
    s["processes"]["tick_on"] = "nav"  # the clock is lockstep


def _infinite_duration(s):
    s["duration_s"] = float("inf")  # written as .inf


def _nan_in_a_vector(s):
    s["initial_state"]["position_ned_m"] = [0.0, float("nan"), 5.0]


def _infinite_mass_in_overrides(s):
    s["vehicle"]["overrides"]["mass_kg"] = float("inf")


def _two_element_vector(s):
    s["initial_state"]["position_ned_m"] = [0.0, 5.0]


def _unknown_thruster_model_in_overrides(s):
    s["vehicle"]["overrides"]["thrusters"] = {"sway_fore": {"model": "tsl_75mm"}}


def _impossible_inertia(s):
    s["vehicle"]["overrides"]["inertia_kgm2"]["yaw"] = 40.0  # > roll + pitch = 0.315 + 28.5


def _zero_inertia(s):
    s["vehicle"]["overrides"]["inertia_kgm2"]["roll"] = 0.0


def _unused_open_loop_section(s):
    s["processes"]["commander"] = "none"


def _unused_references(s):
    s["references"] = [{"t_s": 0.0, "mode": "idle"}]  # processes.references is 'none' (the default)


def _schedule_entry_at_the_end(s):
    s["open_loop"]["schedule"].append({"t_s": 1.0, "commands": {"sway_fore": 0.0}})  # duration_s is 1.0


def _closed_loop(s, **sections):
    s.clear()
    s.update(good_closed_loop(), **sections)


def _reference_after_the_end(s):
    _closed_loop(s)
    s["references"].append({"t_s": 30.0, "mode": "idle"})


def _track_line_negative_speed(s):
    _closed_loop(s, references=[_track_line(speed_m_s=-0.3)])


def _hold_pose_with_line_fields(s):
    _closed_loop(s, references=[{"t_s": 0.0, "mode": "hold_pose", "pose_ned_m": [0.0, 0.5, 5.0], "speed_m_s": 0.5,
                                 "line_end_ned_m": [9.0, 9.0, 5.0]}])


def _reference_below_the_seabed(s):
    _closed_loop(s, references=[{"t_s": 0.0, "mode": "hold_pose", "pose_ned_m": [0.0, 0.5, 80.0]}])


def _hull_below_the_seabed_at_a_reference(s):
    """The CG 0.05 m above the 50 m seabed, the 0.2 m hull reaching 0.05 m into it."""
    _closed_loop(s, references=[{"t_s": 0.0, "mode": "hold_pose", "pose_ned_m": [0.0, 0.5, 49.95]}])


def _hull_below_the_seabed_at_the_start(s):
    s["initial_state"]["position_ned_m"] = [0.0, 0.0, 49.95]


def _hull_out_of_the_water_at_the_start(s):
    s["initial_state"]["position_ned_m"] = [0.0, 0.0, -5.0]


def _heading_of_many_turns(s):
    _closed_loop(s, references=[{"t_s": 0.0, "mode": "hold_pose", "pose_ned_m": [0.0, 0.5, 5.0],
                                 "heading_deg": 7200.0}])


def _weight_for_an_unknown_thruster(s):
    _closed_loop(s)
    s["autopilot"]["thruster_weights"] = {"sway_mid": 2.0}


def _track_line_zero_length(s):
    _closed_loop(s, references=[_track_line(line_end_ned_m=[0.0, 0.0, 8.0])])


def _thruster_off_the_hull_lengthwise(s):
    s["vehicle"]["overrides"]["thrusters"] = {"sway_fore": {"position_body_m": [1.7, 0.0, 0.0]}}  # L/2 = 1.15 m


def _thruster_off_the_hull_radially(s):
    s["vehicle"]["overrides"]["thrusters"] = {"heave_aft": {"position_body_m": [-0.6, 0.0, 0.65]}}  # D/2 = 0.1 m


def _cb_below_cg(s):
    s["vehicle"]["overrides"]["centre_of_buoyancy_body_m"] = [0.0, 0.0, 0.02]


def _heave_gains_without_vertical_thrusters(s):
    _closed_loop(s, autopilot={"dofs": {"sway": {"kp": 20.0}, "heave": {"kp": 40.0, "ki": 3.0}}})
    s["vehicle"]["overrides"]["thrusters"] = {name: {"direction_body": [0.0, 1.0, 0.0]}
                                              for name in ("heave_fore", "heave_aft")}


def _yaw_gains_without_a_yaw_moment(s):
    _closed_loop(s, autopilot={"dofs": {"yaw": {"kd": 5.0}}})
    s["vehicle"]["overrides"]["thrusters"] = {name: {"position_body_m": [0.0, 0.0, 0.0]}
                                              for name in ("sway_fore", "sway_aft")}  # both at the CG


def _unknown_thruster_in_overrides(s):
    s["vehicle"]["overrides"]["thrusters"] = {"sway_mid": {"model": "seabotix_btd150"}}


def _density_in_g_per_cm3(s):
    s["environment"]["water_density_kg_m3"] = 1.025


def _initial_roll_of_many_turns(s):
    s["initial_state"]["rpy_deg"] = [0.0, 0.0, 720.5]


def _physics_timestep_too_long(s):
    s["clock"]["physics_timestep_s"] = 0.025
    s["clock"]["control_period_s"] = 0.05


def _duration_not_a_multiple_of_the_period(s):
    s["duration_s"] = 1.005
    s["clock"]["control_period_s"] = 0.01


def _scripted_references_nothing_follows(s):
    _closed_loop(s)
    s["processes"]["commander"] = "none"
    del s["autopilot"]


def _old_spelling_of_the_scripted_references(s):
    _closed_loop(s)
    s["processes"]["references"] = "scripted"  # the name before the process was named for its folder


def _old_spelling_of_the_mission_planner(s):
    _closed_loop(s)
    del s["references"]
    s["processes"]["references"] = "planner"


def _unused_autopilot_section(s):
    s["autopilot"] = {"dofs": {"sway": {"kp": 20.0}}}  # processes.commander is 'open_loop'


def _surge_speed_without_its_gains(s):
    _closed_loop(s, references=[{"t_s": 0.0, "mode": "surge_speed", "speed_m_s": 0.3, "pose_ned_m": [0.0, 0.0, 5.0]}])


# The test vehicle's top speeds in still water (KnownVehicle, no quadratic damping): surge, the
# 60 N stern propeller against 9 kg/s, 6.67 m/s; sway, the two 22 N tunnel thrusters against
# 12 kg/s, 3.67 m/s.
def _track_line_beyond_top_speed(s):
    _closed_loop(s, references=[_track_line(speed_m_s=7.0, heading_policy="along_line")])


def _track_line_across_the_heading_beyond_top_sway_speed(s):
    _closed_loop(s, references=[_track_line(line_end_ned_m=[0.0, -10.0, 5.0], speed_m_s=4.0)])  # west, heading 0


def _mission_lanes_beyond_top_sway_speed(s):
    _mission(s)  # the case-study vehicle: 2 x 56 N of sway thrust against 18.3 kg/s + 189 kg/m: 0.723 m/s
    s["mission"]["lanes"]["speed_m_s"] = 0.8


def _poi_out_of_reach(s):
    _mission(s)
    s["mission"]["pois"] = [{"id": 0, "position_ne_m": [1.0e6, 0.0]}]  # km typed as m, or a typo


def _sensor_delay_in_milliseconds(s):
    s["sensors"] = {"position": {"delay_s": 250.0}}  # ms typed as s, in a run shorter than that


def _realtime_factor_in_lockstep(s):
    s["clock"]["realtime_factor"] = 5.0  # clock.mode is lockstep


def _mass_in_grams(s):
    s["vehicle"]["overrides"]["mass_kg"] = 63000.0


def _hull_size_in_cm(s):
    s["vehicle"]["overrides"]["hull"] = {"length_m": 230.0, "diameter_m": 20.0}


def _reference_above_the_surface(s):
    _closed_loop(s, references=[{"t_s": 0.0, "mode": "hold_pose", "pose_ned_m": [0.0, 0.5, -1.0]}])


def _track_line_end_above_the_surface(s):
    _closed_loop(s, references=[_track_line(line_end_ned_m=[10.0, 2.0, -2.0])])


def _mission(s):
    s.clear()
    s.update(shipped("poi_survey"))


def _position_tolerance_below_the_resolution(s):
    _mission(s)
    s["mission"]["tolerances"]["position_m"] = 0.05  # sensors.position.resolution_m is 0.1


def _heading_tolerance_below_the_resolution(s):
    _mission(s)
    s["mission"]["tolerances"]["heading_deg"] = 0.25  # sensors.heading.resolution_deg is 0.6: 0.3 deg at best


def _misspelt_track_line_field(s):
    _closed_loop(s, references=[_track_line()])
    s["references"][0]["start_ned_m"] = s["references"][0].pop("line_start_ned_m")


def _gains_for_a_dof_the_autopilot_has_not(s):
    _closed_loop(s)
    s["autopilot"]["dofs"]["roll"] = {"kp": 5.0}


def _misspelt_key_in_overrides(s):
    s["vehicle"]["overrides"]["inertia_kgm2"]["yaww"] = 28.5


# (mutation, field path stderr must name, whether the vehicle file is named too)
CASES = {
    "unknown_key": (_unknown_key, "clock.control_perod_s", False),
    "missing_required_field": (_missing_duration, "duration_s", False),
    "negative_mass_in_overrides": (_negative_mass, "vehicle.overrides.mass_kg", True),
    "zero_duration": (_zero_duration, "duration_s", False),
    "negative_duration": (_negative_duration, "duration_s", False),
    "unknown_thruster_in_schedule": (_unknown_thruster, "open_loop.schedule.0.commands.bow_thruster", False),
    "period_not_multiple_of_timestep": (_period_not_a_multiple, "clock.control_period_s", False),
    "wrong_type_nested": (_wrong_type_nested, "initial_state.position_ned_m.2", False),
    "wrong_type": (_wrong_type, "duration_s", False),
    "quoted_number": (_quoted_number, "duration_s", False),
    "quoted_number_in_a_vector": (_quoted_number_in_a_vector, "initial_state.position_ned_m.1", False),
    "yes_for_a_boolean": (_yes_for_a_boolean, "sensors.position.enabled", False),
    "number_for_a_boolean": (_number_for_a_boolean, "sensors.position.enabled", False),
    "boolean_for_a_number": (_boolean_for_a_number, "open_loop.schedule.0.commands.sway_fore", False),
    "command_out_of_range": (_command_out_of_range, "open_loop.schedule.0.commands.sway_fore", False),
    "nav_ticks_in_lockstep": (_nav_ticks_in_lockstep, "processes.tick_on", False),
    "infinite_duration": (_infinite_duration, "duration_s", False),
    "nan_in_a_vector": (_nan_in_a_vector, "initial_state.position_ned_m.1", False),
    "infinite_mass_in_overrides": (_infinite_mass_in_overrides, "vehicle.overrides.mass_kg", True),
    "two_element_vector": (_two_element_vector, "initial_state.position_ned_m", False),
    "unknown_thruster_model_in_overrides": (_unknown_thruster_model_in_overrides,
                                            "vehicle.overrides.thrusters.sway_fore.model", True),
    "impossible_inertia": (_impossible_inertia, "vehicle.overrides.inertia_kgm2.yaw", True),
    "zero_inertia": (_zero_inertia, "vehicle.overrides.inertia_kgm2.roll", True),
    "unused_open_loop_section": (_unused_open_loop_section, "open_loop", False),
    "unused_references": (_unused_references, "references", False),
    "old_spelling_of_the_scripted_references": (_old_spelling_of_the_scripted_references, "processes.references",
                                                False),
    "old_spelling_of_the_mission_planner": (_old_spelling_of_the_mission_planner, "processes.references", False),
    "schedule_entry_at_the_end": (_schedule_entry_at_the_end, "open_loop.schedule.1.t_s", False),
    "reference_after_the_end": (_reference_after_the_end, "references.1.t_s", False),
    "track_line_negative_speed": (_track_line_negative_speed, "references.0.speed_m_s", False),
    "track_line_zero_length": (_track_line_zero_length, "references.0.line_end_ned_m", False),
    "hold_pose_with_line_fields": (_hold_pose_with_line_fields, "references.0.line_end_ned_m", False),
    "reference_below_the_seabed": (_reference_below_the_seabed, "references.0.pose_ned_m", False),
    "hull_below_the_seabed_at_a_reference": (_hull_below_the_seabed_at_a_reference, "references.0.pose_ned_m",
                                             False),
    "hull_below_the_seabed_at_the_start": (_hull_below_the_seabed_at_the_start, "initial_state.position_ned_m",
                                           False),
    "hull_out_of_the_water_at_the_start": (_hull_out_of_the_water_at_the_start, "initial_state.position_ned_m",
                                           False),
    "heading_of_many_turns": (_heading_of_many_turns, "references.0.heading_deg", False),
    "weight_for_an_unknown_thruster": (_weight_for_an_unknown_thruster, "autopilot.thruster_weights.sway_mid", True),
    "thruster_off_the_hull_lengthwise": (_thruster_off_the_hull_lengthwise,
                                         "vehicle.overrides.thrusters.sway_fore.position_body_m", True),
    "thruster_off_the_hull_radially": (_thruster_off_the_hull_radially,
                                       "vehicle.overrides.thrusters.heave_aft.position_body_m", True),
    "cb_below_cg": (_cb_below_cg, "vehicle.overrides.centre_of_buoyancy_body_m", True),
    "heave_gains_without_vertical_thrusters": (_heave_gains_without_vertical_thrusters, "autopilot.dofs.heave", True),
    "yaw_gains_without_a_yaw_moment": (_yaw_gains_without_a_yaw_moment, "autopilot.dofs.yaw", True),
    "unknown_thruster_in_overrides": (_unknown_thruster_in_overrides, "vehicle.overrides.thrusters.sway_mid", True),
    "density_in_g_per_cm3": (_density_in_g_per_cm3, "environment.water_density_kg_m3", False),
    "initial_roll_of_many_turns": (_initial_roll_of_many_turns, "initial_state.rpy_deg.2", False),
    "physics_timestep_too_long": (_physics_timestep_too_long, "clock.physics_timestep_s", False),
    "duration_not_a_multiple_of_the_period": (_duration_not_a_multiple_of_the_period, "duration_s", False),
    "scripted_references_nothing_follows": (_scripted_references_nothing_follows, "processes.commander", False),
    "unused_autopilot_section": (_unused_autopilot_section, "autopilot", False),
    "realtime_factor_in_lockstep": (_realtime_factor_in_lockstep, "clock.realtime_factor", False),
    "keep_cpu_awake_in_lockstep": (_keep_cpu_awake_in_lockstep, "clock.keep_cpu_awake", False),
    "controlled_dof_without_its_sensor": (_controlled_dof_without_its_sensor, "references.0.enable.sway", False),
    "sensor_delay_in_milliseconds": (_sensor_delay_in_milliseconds, "sensors.position.delay_s", False),
    "surge_speed_without_its_gains": (_surge_speed_without_its_gains, "references.0.mode", False),
    "poi_out_of_reach": (_poi_out_of_reach, "mission.pois.0.position_ne_m", False),
    "track_line_beyond_top_speed": (_track_line_beyond_top_speed, "references.0.speed_m_s", False),
    "track_line_across_the_heading_beyond_top_sway_speed": (_track_line_across_the_heading_beyond_top_sway_speed,
                                                            "references.0.speed_m_s", False),
    "mission_lanes_beyond_top_sway_speed": (_mission_lanes_beyond_top_sway_speed, "mission.lanes.speed_m_s", False),
    "mass_in_grams": (_mass_in_grams, "vehicle.overrides.mass_kg", True),
    "hull_size_in_cm": (_hull_size_in_cm, "vehicle.overrides.mass_kg", True),
    "reference_above_the_surface": (_reference_above_the_surface, "references.0.pose_ned_m", False),
    "track_line_end_above_the_surface": (_track_line_end_above_the_surface, "references.0.line_end_ned_m", False),
    "position_tolerance_below_the_resolution": (_position_tolerance_below_the_resolution,
                                                "mission.tolerances.position_m", False),
    "heading_tolerance_below_the_resolution": (_heading_tolerance_below_the_resolution,
                                               "mission.tolerances.heading_deg", False),
    "misspelt_track_line_field": (_misspelt_track_line_field, "references.0.start_ned_m", False),
    "gains_for_a_dof_the_autopilot_has_not": (_gains_for_a_dof_the_autopilot_has_not, "autopilot.dofs.roll", False),
    "misspelt_key_in_overrides": (_misspelt_key_in_overrides, "vehicle.overrides.inertia_kgm2.yaww", True),
}

# What the message of a case must say besides its field path: the key words of what was expected.
EXPECTED = {
    "density_in_g_per_cm3": ("1.025 kg/m^3 is not the density of water", "expected 900 to 1300 kg/m^3",
                             "fresh water about 1000, sea water about 1025", "g/cm^3"),
    "initial_roll_of_many_turns": ("yaw 720.5 deg is more than a turn", "within -360 to 360"),
    "physics_timestep_too_long": ("0.025 s is too long a physics step", "expected at most 0.01 s",
                                  "MuJoCo's soft contact", "0.005 s"),
    "duration_not_a_multiple_of_the_period": ("1.005 s is not a whole multiple of clock.control_period_s (0.01 s)",
                                              "cut to 1 s", "the nearest being 1 s or 1.01 s"),
    "scripted_references_nothing_follows": ("processes.references 'scripted_references' needs processes.commander "
                                            "'autopilot' or 'external', not 'none'",
                                            "something must follow its references"),
    "old_spelling_of_the_scripted_references": ("'scripted' is now 'scripted_references'",
                                                "write processes.references: scripted_references"),
    "old_spelling_of_the_mission_planner": ("'planner' is now 'mission_planner'",
                                            "write processes.references: mission_planner"),
    "unused_autopilot_section": ("this section is unused: processes.commander is 'open_loop'",
                                 "set processes.commander: autopilot, or remove the section"),
    "realtime_factor_in_lockstep": ("5 is unused: clock.mode is 'lockstep'", "set clock.mode: realtime"),
    "sensor_delay_in_milliseconds": ("250 s is not shorter than duration_s", "would never report",
                                     "sensors.position.enabled: false"),
    "surge_speed_without_its_gains": ("surge_speed needs the surge speed loop's gains, autopilot.dofs.surge_speed",
                                      "the vehicle never moves"),
    "poi_out_of_reach": ("1e+06 m from the start", "the transit alone", "not less than duration_s",
                         "expected a point the run can reach"),
    # gavia_tested, 2.3 x 0.2 m, in the scenario's water (1000 kg/m^3): 48.2 kg as an ellipsoid, 72.3 as a cylinder
    "mass_in_grams": ("63000 kg is more than twice the water the hull displaces", "hull 2.3 x 0.2 m",
                      "48.2 kg as its ellipsoid", "72.3 kg as a cylinder", "rho = 1000 kg/m^3 (the scenario's "
                      "environment.water_density_kg_m3)", "expected 4.82 to 145 kg"),
    "hull_size_in_cm": ("63 kg is less than a tenth of the water the hull displaces", "hull 230 x 20 m",
                        "hull size in cm"),
    "reference_above_the_surface": ("depth -1 m is above the surface", "expected a depth of at least 0 m"),
    "track_line_end_above_the_surface": ("depth -2 m is above the surface", "expected a depth of at least 0 m"),
    "position_tolerance_below_the_resolution": ("0.05 m is finer than the sensor can tell "
                                                "(sensors.position.resolution_m = 0.1 m)", "0.0707 m from it",
                                                "never read as reached", "expected at least 0.0707 m"),
    "heading_tolerance_below_the_resolution": ("sensors.heading.resolution_deg = 0.6 deg",
                                               "expected at least 0.3 deg"),
    "misspelt_track_line_field": ("unknown key", "did you mean 'line_start_ned_m'", "allowed here: t_s, mode, "),
    "gains_for_a_dof_the_autopilot_has_not": ("unknown key", "allowed here: surge, sway, heave, yaw, surge_speed"),
    "misspelt_key_in_overrides": ("did you mean 'yaw'?", "allowed here: roll, pitch, yaw",
                                  f"(merged over the vehicle file {VEHICLE_FILE})"),
    "negative_mass_in_overrides": ("Input should be greater than 0", f"(merged over the vehicle file {VEHICLE_FILE})"),
    # pydantic's lax mode would read these as 1.0, 1, False, False and 1.0
    "quoted_number": ("expected a number, not the text '1.0': remove the quotes",),
    "quoted_number_in_a_vector": ("expected a number, not the text '1': remove the quotes",),
    "yes_for_a_boolean": ("expected true or false, not 'no'",),
    "number_for_a_boolean": ("expected true or false, not 0",),
    "boolean_for_a_number": ("expected a number, not true",),
    "wrong_type_nested": ("expected a number, not the text 'deep'",),
    "track_line_beyond_top_speed": ("7 m/s forward is beyond the vehicle's top speed in surge",
                                    "at most 60 N forward", "linear 9 kg/s, quadratic 0 kg/m",
                                    "balances at 6.67 m/s in still water", "expected at most 6.67 m/s"),
    "track_line_across_the_heading_beyond_top_sway_speed": ("4 m/s to port (the line at 270 deg to the held heading)",
                                                            "top speed in sway", "at most 44 N to port",
                                                            "balances at 3.67 m/s"),
    "mission_lanes_beyond_top_sway_speed": ("0.8 m/s to starboard (lanes or the steps between them flown by sway)",
                                            "at most 112 N to starboard", "linear 18.3 kg/s, quadratic 189 kg/m",
                                            "balances at 0.723 m/s"),
    "keep_cpu_awake_in_lockstep": ("is unused: clock.mode is 'lockstep'", "only 'realtime' sleeps between ticks"),
    "controlled_dof_without_its_sensor": ("sway is to be controlled (hold_pose, autopilot.dofs.sway has gains)",
                                          "sensors.position.enabled is false", "never measure it"),
}


@pytest.mark.parametrize("case", CASES)
def test_malformed_scenario_is_rejected_before_anything_starts(runner, case):
    mutate, field_path, names_vehicle = CASES[case]
    spec = good()
    mutate(spec)
    path = runner.write(spec, f"{case}.yaml")
    p = cli(*run_args(runner, path))

    assert p.returncode == 2, p.stderr
    assert str(path) in p.stderr
    assert f"field '{field_path}'" in p.stderr, p.stderr
    if names_vehicle:
        assert str(VEHICLE_FILE) in p.stderr
    if case == "period_not_multiple_of_timestep":
        assert "control_period_s" in p.stderr
    if case.startswith(("infinite", "nan")):
        assert "expected a finite number" in p.stderr
    if case == "hull_out_of_the_water_at_the_start":
        assert "the whole hull is above the surface" in p.stderr, p.stderr
    if case.startswith("hull_below_the_seabed"):
        assert "the hull reaches down to 50.05 m, into the seabed" in p.stderr, p.stderr
        assert "at most 49.9 m, where the hull rests on the seabed" in p.stderr, p.stderr
    if case == "impossible_inertia":
        assert "more than roll + pitch" in p.stderr
    if case == "unused_open_loop_section":
        assert "processes.commander is 'none'" in p.stderr
    if case == "unused_references":
        assert "processes.references is 'none'" in p.stderr
    if case.endswith("at_the_end") or case.endswith("after_the_end"):
        assert "never take effect" in p.stderr
    if case == "cb_below_cg":
        assert "unstable in roll and pitch" in p.stderr
    if case.endswith(("_thrusters", "_moment")):
        assert "no thruster acts in that direction" in p.stderr
    if case == "unknown_thruster_in_overrides":
        assert "unknown thruster; the vehicle" in p.stderr and "stern, sway_fore, sway_aft, heave_fore, heave_aft" \
            in p.stderr, p.stderr
    if case == "two_element_vector":
        assert "expected a list of 3 numbers" in p.stderr
    for words in EXPECTED.get(case, ()):
        assert words in p.stderr, p.stderr
    if "vehicle.overrides." in field_path:  # the scenario file, where the overrides are, leads the line
        assert f"{path}: field '{field_path}'" in p.stderr, p.stderr
    assert "Value error" not in p.stderr and "(top level)" not in p.stderr, p.stderr
    assert not runner.runs_dir.exists() or not any(runner.runs_dir.iterdir()), "a run folder was created"
    assert p.stdout == ""


def test_numbers_with_an_exponent_and_no_point_are_numbers(runner):
    """YAML 1.1 (PyYAML) reads 5e-3 as text; the scenario loader reads it as the number it is, in
    a file and in a --set value alike."""
    from auvsim.schema import yaml_value

    path = runner.write(good(), "exponent.yaml")
    path.write_text(path.read_text().replace("physics_timestep_s: 0.005", "physics_timestep_s: 5e-3"))
    assert "5e-3" in path.read_text()
    assert load_scenario(path).scenario.clock.physics_timestep_s == 0.005
    assert yaml_value("1e3") == 1000.0 and yaml_value("-2E-1") == -0.2 and yaml_value("'1e3'") == "1e3"
    assert [yaml_value(v) for v in ("2.5e1", "2.e1", ".2e2", "+20.0e0")] == [25.0, 20.0, 20.0, 20.0]


def test_the_good_scenarios_of_these_cases_validate(runner):
    """The cases above differ from a valid scenario by one change only."""
    p = cli("validate", runner.write(good()), runner.write(good_closed_loop()))
    assert p.returncode == 0, p.stderr


@pytest.mark.parametrize("reference", [
    {"t_s": 0.5, "mode": "hold_pose", "pose_ned_m": [0.0, 0.5, 5.0]},  # a first entry after t = 0
    {"t_s": 0.0, "mode": "surge_speed", "speed_m_s": -0.2, "pose_ned_m": [0.0, 0.0, 5.0]},  # astern
    {"t_s": 0.0, "mode": "surge_speed", "speed_m_s": 0.0, "pose_ned_m": [0.0, 0.0, 5.0]},
    _track_line(line_start_ned_m=[0.0, 0.0, 5.0], line_end_ned_m=[0.0, 0.1, 5.0]),  # short, and not north
    _track_line(speed_m_s=6.5, heading_policy="along_line"),  # just under the top speed, 6.67 m/s
    _track_line(line_end_ned_m=[0.0, -10.0, 5.0], speed_m_s=3.5),  # by sway, under its 3.67 m/s
    _track_line(line_end_ned_m=[0.0, -10.0, 5.0], speed_m_s=5.0,  # sideways, but sway is not asked
                enable={"surge": True, "sway": False, "heave": True, "yaw": True}),
], ids=["starts_late", "surge_speed_astern", "surge_speed_zero", "short_track_line", "near_top_speed",
        "near_top_sway_speed", "fast_line_without_sway"])
def test_references_that_look_odd_but_work_are_accepted(runner, reference):
    spec = good_closed_loop()
    spec["references"] = [reference]
    spec["autopilot"]["dofs"]["surge_speed"] = {"kp": 50.0}  # what surge_speed needs
    assert load_scenario(runner.write(spec)).scenario.references[0].t_s == reference["t_s"]


@pytest.mark.parametrize("command", [1.5, -1.5, 1.0000001])
def test_schema_rejects_out_of_range_schedule_commands(runner, command):
    """Open-loop commands live in [-1, 1]: anything outside is a schema error naming the field."""
    spec = good()
    spec["open_loop"]["schedule"][0]["commands"]["sway_aft"] = command
    path = runner.write(spec)
    with pytest.raises(ScenarioError) as e:
        load_scenario(path)
    assert str(path) in str(e.value)
    assert "field 'open_loop.schedule.0.commands.sway_aft'" in str(e.value)


@pytest.mark.parametrize("command", [1.0, -1.0, 0.0])
def test_schema_accepts_schedule_commands_at_the_limits(runner, command):
    spec = good()
    spec["open_loop"]["schedule"][0]["commands"]["sway_aft"] = command
    assert load_scenario(runner.write(spec)).scenario.open_loop.schedule[0].commands["sway_aft"] == command


def test_depth_above_the_surface_is_fine_without_heave_control(runner):
    """A reference's depth is read only with heave enabled; an unused one is not checked."""
    spec = good_closed_loop()
    spec["references"][0].update(pose_ned_m=[0.0, 0.5, -1.0], enable={"heave": False})
    assert load_scenario(runner.write(spec)).scenario.references[0].pose_ned_m[2] == -1.0


def test_a_long_run_is_held_to_whole_control_periods_too(runner):
    """100 000.004 s at 0.1 s is 1 000 000.04 periods: refused, though the fraction is small
    against the number of periods; 100 000 s is accepted."""
    spec = good()
    spec["clock"]["control_period_s"] = 0.1
    spec["duration_s"] = 100000.004
    with pytest.raises(ScenarioError) as e:
        load_scenario(runner.write(spec))
    assert "field 'duration_s'" in str(e.value) and "not a whole multiple" in str(e.value)
    spec["duration_s"] = 100000.0
    assert load_scenario(runner.write(spec)).scenario.duration_s == 100000.0


def test_tolerances_the_rounding_sensors_can_meet_are_accepted(runner):
    """The demo's sensors round to 0.1 m and 0.6 deg: half a step (0.05 m, 0.3 deg), and 0.1 / sqrt(2)
    = 0.0707 m in the horizontal, can always be read."""
    spec = shipped("poi_survey")
    spec["mission"]["tolerances"].update(position_m=0.071, depth_m=0.05, heading_deg=0.3)
    assert load_scenario(runner.write(spec)).scenario.mission.tolerances.position_m == 0.071


def test_a_vehicle_file_alone_is_checked_for_its_mass_in_fresh_water(runner):
    bad = runner.tmp_path / "grams.yaml"
    bad.write_text(VEHICLE_FILE.read_text().replace("mass_kg: 63.0", "mass_kg: 63000.0", 1))
    p = cli("validate", bad)
    assert p.returncode == 2
    assert f"{bad}: field 'mass_kg': 63000 kg is more than twice the water the hull displaces" in p.stderr, p.stderr
    assert "rho = 1000 kg/m^3 (a vehicle file alone is checked in fresh water)" in p.stderr, p.stderr


def test_the_mass_check_uses_the_scenarios_water(runner):
    """Brine at 1300 kg/m^3: gavia_tested's ellipsoid displaces 62.6 kg, a tenth of it is 6.26 kg."""
    spec = good()
    spec["environment"]["water_density_kg_m3"] = 1300.0
    spec["vehicle"]["overrides"]["mass_kg"] = 6.0
    with pytest.raises(ScenarioError) as e:
        load_scenario(runner.write(spec))
    assert "6 kg is less than a tenth of" in str(e.value) and "rho = 1300 kg/m^3" in str(e.value), e.value
    spec["vehicle"]["overrides"]["mass_kg"] = 6.5
    assert load_scenario(runner.write(spec)).vehicle.mass_kg == 6.5


def test_the_mass_check_takes_an_open_frame_vehicle(runner):
    """A Girona 500-like hovering vehicle: envelope 1.5 x 1.0 m, 140 kg, where the ellipsoid of that
    envelope would displace 785 kg: above a tenth of it, so accepted."""
    spec = good()
    spec["vehicle"]["overrides"].update(mass_kg=140.0, hull={"length_m": 1.5, "diameter_m": 1.0},
                                        inertia_kgm2={"roll": 10.0, "pitch": 15.0, "yaw": 15.0})
    assert load_scenario(runner.write(spec)).vehicle.mass_kg == 140.0


def test_a_key_given_twice_is_rejected_with_its_line(runner):
    """Plain YAML keeps the last of two equal keys; a scenario file must not."""
    path = runner.write(good())
    text = path.read_text()
    path.write_text(text + "duration_s: 5.0\n")
    p = cli(*run_args(runner, path))
    assert p.returncode == 2, p.stderr
    line = len(text.splitlines()) + 1
    first = next(i for i, s in enumerate(text.splitlines(), 1) if s.startswith("duration_s:"))
    assert f"{path}: line {line}: key 'duration_s' is given twice" in p.stderr, p.stderr
    assert f"first on line {first}" in p.stderr
    assert not runner.runs_dir.exists() or not any(runner.runs_dir.iterdir()), "a run folder was created"


def test_a_yaml_syntax_error_names_the_file_and_the_line(runner):
    path = runner.write(good())
    path.write_text(path.read_text() + "extra: [1.0, 2.0\n")
    p = cli(*run_args(runner, path))
    assert p.returncode == 2, p.stderr
    assert p.stderr.startswith(f"{path}: line "), p.stderr
    assert "not valid YAML: expected ',' or ']'" in p.stderr, p.stderr
    assert "<unicode string>" not in p.stderr and "Traceback" not in p.stderr, p.stderr
    assert not runner.runs_dir.exists() or not any(runner.runs_dir.iterdir()), "a run folder was created"


def test_an_error_in_the_vehicle_file_itself_names_the_vehicle_file_and_the_overrides(runner):
    """Only what the overrides set is reported against the scenario file."""
    vehicle = runner.tmp_path / "vehicle.yaml"
    vehicle.write_text(VEHICLE_FILE.read_text().replace("description:", "descripton:", 1))
    spec = good()
    spec["vehicle"]["file"] = str(vehicle)
    path = runner.write(spec)
    with pytest.raises(ScenarioError) as e:
        load_scenario(path)
    assert str(e.value).startswith(f"{vehicle} (with vehicle.overrides of {path}): field 'descripton': unknown key "
                                   f"(not in the schema; check the spelling); did you mean 'description'? (allowed "
                                   f"here: name, description, hull, mass_kg, "), e.value


def test_a_key_given_twice_in_the_vehicle_file_is_rejected(runner):
    vehicle = runner.tmp_path / "vehicle.yaml"
    vehicle.write_text(VEHICLE_FILE.read_text().replace("mass_kg: 63.0", "mass_kg: 63.0\nmass_kg: 70.0", 1))
    spec = good()
    spec["vehicle"]["file"] = str(vehicle)
    path = runner.write(spec)
    with pytest.raises(ScenarioError) as e:
        load_scenario(path)
    assert str(e.value).startswith(f"{path}: field 'vehicle.file': '{vehicle}' ({vehicle}): line "), e.value
    assert "key 'mass_kg' is given twice" in str(e.value)


def test_a_dof_no_thruster_acts_in_is_fine_with_zero_gains(runner):
    """Heave gains are what needs a vertical thruster, not the vehicle's lack of one."""
    spec = good_closed_loop()
    spec["vehicle"]["overrides"]["thrusters"] = {name: {"direction_body": [0.0, 1.0, 0.0]}
                                                 for name in ("heave_fore", "heave_aft")}
    spec["autopilot"]["dofs"]["heave"] = {"kp": 0.0}
    assert len(load_scenario(runner.write(spec)).thrusters) == 5


def test_validate_checks_a_vehicle_file_as_a_vehicle(runner):
    bad = runner.tmp_path / "bad_vehicle.yaml"
    bad.write_text(VEHICLE_FILE.read_text().replace("mass_kg: 63.0", "mass_kg: -63.0", 1))
    p = cli("validate", VEHICLE_FILE, bad)
    assert p.returncode == 2
    assert p.stdout == f"{VEHICLE_FILE}: ok (vehicle file: gavia_tested, 5 thrusters)\n"
    assert f"{bad}: field 'mass_kg': Input should be greater than 0" in p.stderr
    assert "unknown key" not in p.stderr


def test_run_says_a_vehicle_file_is_not_a_scenario(runner):
    p = cli(*run_args(runner, VEHICLE_FILE))
    assert p.returncode == 2
    assert "this is a vehicle file, not a scenario" in p.stderr and "unknown key" not in p.stderr
    assert not runner.runs_dir.exists()


def test_shipped_vehicles_pass_the_sanity_checks():
    """The checks on thruster sites, CB and inertia hold for every vehicle file in vehicles/."""
    from auvsim.schema import load_vehicle
    paths = sorted(VEHICLE_FILE.parent.glob("*.yaml"))
    assert len(paths) >= 3
    for path in paths:
        vehicle, thrusters = load_vehicle(path)
        assert vehicle.centre_of_buoyancy_body_m[2] <= 0.0 and thrusters, path


def _sweep(runner, path, *sets: str) -> CliResult:
    args = ["sweep", path, "--runs-dir", runner.runs_dir, "--quiet"]
    for s in sets:
        args += ["--set", s]
    return cli(*args)


@pytest.mark.parametrize("bad_set, expected", [
    ("duration_s.x=1", "--set duration_s.x=1: 'duration_s' is not a section"),
    ("open_loop.schedule.4.t_s=1", "--set open_loop.schedule.4.t_s=1: 'open_loop.schedule' is a list of 1 entries"),
])
def test_sweep_rejects_a_set_path_the_scenario_cannot_take(runner, bad_set, expected):
    p = _sweep(runner, runner.write(good()), "seed=1,2", bad_set)
    assert p.returncode == 2, p.stderr
    assert expected in p.stderr and "Traceback" not in p.stderr, p.stderr
    assert not runner.runs_dir.exists(), "a sweep folder was created"


def test_sweep_names_the_source_scenario_and_the_set_values_of_a_bad_variant(runner):
    path = runner.write(good())
    p = _sweep(runner, path, "vehicle.overrides.net_buoyancy_n=0,abc", "seed=3")
    assert p.returncode == 2, p.stderr
    named = f"{path} (with --set vehicle.overrides.net_buoyancy_n=abc --set seed=3)"
    assert f"auvsim sweep: {named} is invalid" in p.stderr, p.stderr
    assert f"{named}: field 'vehicle.overrides.net_buoyancy_n'" in p.stderr, p.stderr
    assert "auvsim-sweep-" not in p.stderr  # not the scratch copy the variant was checked in
    assert not runner.runs_dir.exists(), "a sweep folder was created"


def test_two_sweeps_in_the_same_second_get_their_own_folders(tmp_path):
    from auvsim.sweep import _unique_dir
    first, second, third = (_unique_dir(tmp_path / "runs", "s-sweep-20240101-120000") for _ in range(3))
    assert (first.name, second.name, third.name) == ("s-sweep-20240101-120000", "s-sweep-20240101-120000-2",
                                                     "s-sweep-20240101-120000-3")
    assert all(d.is_dir() for d in (first, second, third))


def test_files_that_are_not_text_or_point_at_the_wrong_thing_are_refused_and_validate_goes_on(runner):
    """A file that is not UTF-8 (random bytes, a Latin-1 description), a vehicle.file that is a folder
    or a scenario: each refused with its own line naming file and field; validate checks every file
    it is given and exits 2 when any is bad."""
    tmp = runner.tmp_path
    (tmp / "bytes.yaml").write_bytes(bytes(range(128, 256)))
    (tmp / "latin1.yaml").write_bytes("name: x\ndescription: caf\u00e9\n".encode("latin-1"))
    (tmp / "a_folder").mkdir()
    folder = good()
    folder["vehicle"]["file"] = str(tmp / "a_folder")
    scenario_as_vehicle = good()
    scenario_as_vehicle["vehicle"]["file"] = str(REPO / "scenarios" / "cs1_sway_50mm.yaml")
    files = [tmp / "bytes.yaml", tmp / "latin1.yaml", runner.write(folder, "folder.yaml"),
             runner.write(scenario_as_vehicle, "scenario_as_vehicle.yaml"), runner.write(good(), "fine.yaml")]
    p = cli("validate", *files)
    assert p.returncode == 2 and "Traceback" not in p.stderr, p.stderr
    assert f"{files[0]}: not UTF-8 text (byte 0x80 at offset 0)" in p.stderr
    assert f"{files[1]}: not UTF-8 text (byte 0xe9 at offset 24)" in p.stderr
    assert f"{files[2]}: field 'vehicle.file'" in p.stderr and "is a folder, not a vehicle file" in p.stderr
    assert f"{files[3]}: field 'vehicle.file'" in p.stderr and "is a scenario, not a vehicle file" in p.stderr
    assert f"{files[4]}: ok" in p.stdout


def test_no_thrust_in_a_direction_is_a_top_speed_of_zero(tmp_path):
    """gavia_base has no sway thrusters: its top sway speed is 0, with quadratic damping only too
    (no 0/0), while its surge top speed is the stern thruster's against the surge damping."""
    from auvsim.schema import load_vehicle, top_speed_m_s

    text = (REPO / "vehicles" / "gavia_base.yaml").read_text()
    vehicle, thrusters = load_vehicle(REPO / "vehicles" / "gavia_base.yaml")
    assert top_speed_m_s(vehicle, thrusters, "sway", 1.0, 1000.0) == (0.0, 0.0)
    path = tmp_path / "no_linear_sway.yaml"
    sway_line = next(line for line in text.splitlines() if line.strip().startswith("sway:"))
    path.write_text(text.replace(sway_line, "  sway: {linear: 0.0, quadratic: 100.0}"))
    vehicle, thrusters = load_vehicle(path)
    assert top_speed_m_s(vehicle, thrusters, "sway", -1.0, 1000.0) == (0.0, 0.0)
    force_n, top_m_s = top_speed_m_s(vehicle, thrusters, "surge", 1.0, 1000.0)
    assert force_n > 0.0 and 0.0 < top_m_s < math.inf


# ------------------------------------------------------------------ files the YAML loader must not choke on


def test_aliases_a_scenario_may_use_are_fine(runner):
    """An anchor reused a few times (one thruster model's fields for two thrusters) stays far under
    the budget and loads to the same values as written out."""
    spec = good()
    spec["vehicle"]["overrides"]["thrusters"] = {"sway_fore": "PLACEHOLDER_A", "sway_aft": "PLACEHOLDER_B"}
    path = runner.write(spec, "anchors.yaml")
    text = path.read_text().replace("PLACEHOLDER_A", "&lag {lag: {type: first_order, time_constant_s: 0.2}}")
    path.write_text(text.replace("PLACEHOLDER_B", "*lag"))
    thrusters = {t.name: t for t in load_scenario(path).thrusters}
    assert thrusters["sway_fore"].lag.time_constant_s == thrusters["sway_aft"].lag.time_constant_s == 0.2


def _control_character(tmp, good_text):
    path = tmp / "nul.yaml"
    path.write_text(good_text.replace("name: bad_input\n", "name: bad_input\n# a comment\x00 with a NUL\n", 1))
    return path, ("line 2, column 12: character 0x00 (NUL) is not allowed in a YAML file",
                  "expected printable UTF-8 text")


def _bell(tmp, good_text):
    path = tmp / "bell.yaml"
    path.write_text(good_text.replace("name: bad_input\n", "name: bad_input\ndescription: ding\x07\n", 1))
    return path, ("line 2, column 18: character 0x07 is not allowed in a YAML file",)


def _deep_flow(tmp, good_text):
    path = tmp / "deep_flow.yaml"
    path.write_text(good_text + "description: " + "[" * 5000 + "]" * 5000 + "\n")
    line = len(good_text.splitlines()) + 1
    # the top-level mapping is the first level: the 50th bracket (column 13 + 50) is the 51st
    return path, (f"line {line}, column 63: nested deeper than 50 levels of mappings and lists",
                  "expected at most 50")


def _deep_block(tmp, good_text):
    path = tmp / "deep_block.yaml"
    path.write_text(good_text + "description:\n" + "".join("  " * k + "- \n" for k in range(1, 400)))  # 160 KB
    return path, ("nested deeper than 50 levels",)


def _empty(tmp, good_text):
    path = tmp / "empty.yaml"
    path.write_text("")
    return path, ("the file is empty (or holds only comments): expected a mapping of fields at the top level",)


def _comments_only(tmp, good_text):
    path = tmp / "comments.yaml"
    path.write_text("# nothing yet\n\n# still nothing\n")
    return path, ("the file is empty (or holds only comments)",)


def _over_the_size_limit(tmp, good_text):
    """Valid but for 2 MiB of comments: refused by its size, before it is read."""
    path = tmp / "big.yaml"
    path.write_text(good_text + ("#" * 1023 + "\n") * 2048)
    return path, (f"{path.stat().st_size} bytes is more than the 1 MiB (1048576 bytes) a scenario or vehicle "
                  f"file may have", "expected a file of at most 1 MiB")


def _a_folder(tmp, good_text):
    path = tmp / "folder.yaml"
    path.mkdir()
    return path, ("is a folder, not a file: expected a YAML file",)


def _a_fifo(tmp, good_text):
    """Opening a FIFO for reading blocks until a writer comes: it must not even be opened."""
    path = tmp / "fifo.yaml"
    os.mkfifo(path)
    return path, ("is a FIFO (named pipe), not a regular file: expected a YAML file",)


def _a_device(tmp, good_text):
    return Path("/dev/zero"), ("is a character device, not a regular file: expected a YAML file",)


def _recursive_alias(tmp, good_text):
    path = tmp / "recursive.yaml"
    path.write_text(good_text + "description: &itself [1, *itself]\n")
    line = len(good_text.splitlines()) + 1
    return path, (f"line {line}, column 26: alias '*itself' refers to the list or mapping it is in",)


LOADER_CASES = {f.__name__.lstrip("_"): f for f in (_control_character, _bell, _deep_flow, _deep_block,
                                                   _recursive_alias, _empty, _comments_only, _over_the_size_limit,
                                                   _a_folder, _a_fifo, _a_device)}
# Run through the real command only (test_bad_input_cli.py), under its memory and wall limits: a
# FIFO used to hang the open and /dev/zero to read without end, which in this process would take
# the whole test session with them.
END_TO_END_LOADER_CASES = ("control_character", "a_fifo", "a_device")


@pytest.mark.parametrize("case", [c for c in LOADER_CASES if c not in END_TO_END_LOADER_CASES])
def test_files_the_loader_cannot_take_are_refused_with_their_position(runner, case):
    """Each refused with exit 2, the file (and line and column where there is one) and what was
    expected, no traceback, nothing started (deep nesting raised RecursionError, a NUL byte
    ReaderError)."""
    good_text = runner.write(good(), "good.yaml").read_text()
    path, expected = LOADER_CASES[case](runner.tmp_path, good_text)
    p = cli(*run_args(runner, path))
    assert p.returncode == 2, p.stderr[-2000:]
    assert p.stderr.startswith(f"{path}: "), p.stderr[-2000:]
    for words in expected:
        assert words in p.stderr, p.stderr[-2000:]
    assert "Traceback" not in p.stderr, p.stderr[-2000:]
    assert not runner.runs_dir.exists() or not any(runner.runs_dir.iterdir()), "a run folder was created"


def test_a_file_of_exactly_the_size_limit_is_read(runner):
    """The limit is inclusive: a valid scenario padded with comments to 1 MiB loads."""
    from auvsim.schema import MAX_FILE_BYTES
    path = runner.write(good(), "at_the_limit.yaml")
    text = path.read_text()
    pad = MAX_FILE_BYTES - len(text.encode())
    path.write_text(text + "#" * (pad - 1) + "\n")
    assert path.stat().st_size == MAX_FILE_BYTES == 1 << 20
    assert load_scenario(path).scenario.name == "bad_input"


# ------------------------------------------------------------------------------------- vehicle.file

SHIPPED_VEHICLES = "case_study, gavia_base, gavia_tested"  # vehicles/*.yaml


def _with_vehicle(runner, file: str, filename: str = "scenario.yaml", overrides: bool = True) -> Path:
    spec = good()
    spec["vehicle"]["file"] = file
    if not overrides:
        spec["vehicle"]["overrides"] = {}
    return runner.write(spec, filename)


def _vehicle_error(path: Path) -> str:
    p = cli("run", path, "--runs-dir", path.parent / "runs", "--quiet")
    assert p.returncode == 2, p.stderr
    assert "Traceback" not in p.stderr, p.stderr
    assert not (path.parent / "runs").exists(), "a run folder was created"
    return p.stderr


@pytest.mark.parametrize("system_file", ["/etc/shadow", "/etc/passwd"])
def test_a_vehicle_file_that_is_no_yaml_file_is_not_read(runner, system_file):
    """A vehicle file must be named *.yaml or *.yml: a path to anything else (a system file, read
    as root) is refused by its name, before it is opened, naming the scenario and the field."""
    path = _with_vehicle(runner, system_file)
    err = _vehicle_error(path)
    assert err.startswith(f"{path}: field 'vehicle.file': '{system_file}' ({system_file}): not a vehicle file: "
                          f"expected a file named *.yaml or *.yml"), err
    assert "is a scenario" not in err and "mapping" not in err, err


def test_a_vehicle_file_named_otherwise_is_refused_though_it_holds_a_vehicle(runner):
    vehicle = runner.tmp_path / "vehicle.txt"
    vehicle.write_text(VEHICLE_FILE.read_text())
    err = _vehicle_error(_with_vehicle(runner, str(vehicle)))
    assert f"field 'vehicle.file': '{vehicle}' ({vehicle}): not a vehicle file: expected a file named *.yaml or " \
           f"*.yml" in err, err


def test_a_vehicle_file_that_does_not_exist_lists_the_shipped_vehicles(runner):
    path = _with_vehicle(runner, "../vehicles/gavia_tsted.yaml")
    resolved = (runner.tmp_path / "../vehicles/gavia_tsted.yaml").resolve()
    err = _vehicle_error(path)
    assert err.startswith(f"{path}: field 'vehicle.file': '../vehicles/gavia_tsted.yaml' ({resolved}): no such "
                          f"file"), err
    assert f"the shipped vehicles ({REPO / 'vehicles'}): {SHIPPED_VEHICLES}" in err, err
    assert "name one without a path, e.g. vehicle.file: gavia_tested" in err, err


def test_a_vehicle_name_that_is_not_shipped_says_where_it_was_looked_for(runner):
    err = _vehicle_error(_with_vehicle(runner, "gavia_testd"))
    assert f"'gavia_testd' (looked for as {runner.tmp_path / 'gavia_testd.yaml'}, then " \
           f"{REPO / 'vehicles' / 'gavia_testd.yaml'}): no such file" in err, err
    assert "did you mean 'gavia_tested'?" in err and SHIPPED_VEHICLES in err, err


@pytest.mark.parametrize("name", ["gavia_tested", "gavia_tested.yaml"])
def test_a_shipped_vehicle_can_be_named_without_a_path(runner, name):
    r = load_scenario(_with_vehicle(runner, name))
    assert r.vehicle_path == REPO / "vehicles" / "gavia_tested.yaml"
    assert r.vehicle.name == "gavia_tested"


def test_a_vehicle_named_without_a_path_is_first_looked_for_next_to_the_scenario(runner):
    own = runner.tmp_path / "gavia_tested.yaml"
    own.write_text(VEHICLE_FILE.read_text().replace("name: gavia_tested", "name: my_gavia", 1))
    r = load_scenario(_with_vehicle(runner, "gavia_tested"))
    assert r.vehicle_path == own and r.vehicle.name == "my_gavia"


def test_a_vehicle_file_that_is_a_fifo_is_not_opened(runner):
    fifo = runner.tmp_path / "vehicle.yaml"
    os.mkfifo(fifo)
    err = _vehicle_error(_with_vehicle(runner, str(fifo)))
    assert f"field 'vehicle.file': '{fifo}' ({fifo}): is a FIFO (named pipe), not a regular file" in err, err


@pytest.mark.parametrize("content, problem", [
    ("- 1\n- 2\n", "expected a mapping of fields at the top level, not a list"),
    ("name: [1, 2\n", "line 2, column 1: not valid YAML"),
    ("", "the file is empty (or holds only comments)"),
])
def test_an_unreadable_vehicle_file_names_the_scenario_the_field_and_the_path(runner, content, problem):
    vehicle = runner.tmp_path / "elsewhere" / "vehicle.yaml"
    vehicle.parent.mkdir()
    vehicle.write_text(content)
    err = _vehicle_error(_with_vehicle(runner, "elsewhere/vehicle.yaml"))
    assert err.startswith(f"{runner.tmp_path / 'scenario.yaml'}: field 'vehicle.file': 'elsewhere/vehicle.yaml' "
                          f"({vehicle}): {problem}"), err


def test_an_error_in_a_vehicle_file_without_overrides_names_the_scenario(runner):
    vehicle = runner.tmp_path / "vehicle.yaml"
    vehicle.write_text(VEHICLE_FILE.read_text().replace("mass_kg: 63.0", "mass_kg: -63.0", 1))
    path = _with_vehicle(runner, str(vehicle), overrides=False)
    with pytest.raises(ScenarioError) as e:
        load_scenario(path)
    assert str(e.value).startswith(f"{vehicle} (vehicle.file of {path}): field 'mass_kg': Input should be greater "
                                   f"than 0"), e.value


def test_a_sweep_of_a_scenario_naming_a_shipped_vehicle_finds_it(runner):
    """A sweep writes its variants elsewhere: the vehicle is found as the scenario itself finds it."""
    from auvsim.sweep import check_variants
    variants = check_variants(_with_vehicle(runner, "gavia_tested"), [("seed", [1, 2])])
    assert [r.vehicle_path for _, _, r in variants] == [REPO / "vehicles" / "gavia_tested.yaml"] * 2


# ------------------------------------------------------------------------ values the plant cannot take

INT64_MAX = 2**63 - 1  # the plant reads seed as a signed 64-bit integer (plant_mujoco vehicle_config.cpp)


@pytest.mark.parametrize("seed", [INT64_MAX + 1, 2**64, 10**30, -1])
def test_a_seed_outside_the_plants_integer_range_is_refused(runner, seed):
    spec = good()
    spec["seed"] = seed
    path = runner.write(spec)
    with pytest.raises(ScenarioError) as e:
        load_scenario(path)
    assert str(e.value).startswith(f"{path}: field 'seed': "), e.value
    assert "expected an integer from 0 to 9223372036854775807 (2^63 - 1" in str(e.value), e.value


def test_the_largest_seed_the_plant_takes_is_accepted(runner):
    spec = good()
    spec["seed"] = INT64_MAX
    assert load_scenario(runner.write(spec)).scenario.seed == INT64_MAX


@pytest.mark.parametrize("duration_s", [1e23, 1e300, 1e13])
def test_a_duration_whose_microseconds_overflow_the_plants_clock_is_refused(runner, duration_s):
    """utime is int64 microseconds: 2^63 - 1 us is 9.22e12 s; 1e23 s once gave `the plant ended at
    t = 0 s` (its tick count overflowed)."""
    spec = good()
    spec["duration_s"] = duration_s
    path = runner.write(spec)
    with pytest.raises(ScenarioError) as e:
        load_scenario(path)
    assert str(e.value).startswith(f"{path}: field 'duration_s': {duration_s:g} s "), e.value
    assert "expected at most 9.22337e+12 s" in str(e.value) and "64-bit" in str(e.value), e.value


def _long(runner, duration_s: float, name: str = "long") -> Path:
    spec = good()
    spec["duration_s"] = duration_s
    return runner.write(spec, f"{name}.yaml")


def test_validate_tells_the_expected_ticks_log_and_wall_time_of_a_long_run(runner):
    """60000 s (60 s typed in milliseconds) at 0.05 s: 1 200 001 ticks; validate says so on stderr,
    with the log size and the wall time, and still exits 0 (it is valid)."""
    from auvsim.schema import estimate_run
    path = _long(runner, 60000.0)
    p = cli("validate", path)
    assert p.returncode == 0, p.stderr
    e = estimate_run(load_scenario(path))
    assert e.ticks == 1_200_001
    assert f"{path}: a long run: 1200001 ticks (60000 s at clock.control_period_s 0.05 s)" in p.stderr, p.stderr
    assert f"a bus log of about {e.log_bytes / 1e9:.2g} GB" in p.stderr, p.stderr
    assert "of wall time" in p.stderr and "is duration_s in seconds?" in p.stderr, p.stderr


def test_validate_says_nothing_more_of_a_usual_run(runner):
    p = cli("validate", _long(runner, 600.0))
    assert p.returncode == 0 and p.stderr == "", p.stderr


def test_run_refuses_a_run_beyond_the_cap_without_long_run(runner):
    """Two simulated days: beyond the 1-day cap, refused (exit 2, nothing started) unless --long-run."""
    path = _long(runner, 172800.0)
    p = cli(*run_args(runner, path))
    assert p.returncode == 2, p.stderr
    assert f"{path}: field 'duration_s': 172800 s is more than a run may take without --long-run" in p.stderr, \
        p.stderr
    assert "give --long-run to run it anyway" in p.stderr and "nothing was started" in p.stderr, p.stderr
    assert not runner.runs_dir.exists() or not any(runner.runs_dir.iterdir()), "a run folder was created"


# ------------------------------------------------------------------------------- coverage grid

def test_a_coverage_grid_too_fine_for_the_rectangle_is_refused(runner):
    """cell_size_m 0.002 on the demo's 20 x 4 m rectangle is 10000 x 2000 = 20 million cells (the
    metrics took 204 s after the run); the budget is 100 000 cells, so the smallest cell is
    sqrt(80 m^2 / 100 000) = 0.0283 m, and 0.0284 m with whole cells (705 x 141)."""
    spec = shipped("poi_survey")
    spec["mission"]["camera"]["cell_size_m"] = 0.002
    path = runner.write(spec, "fine_grid.yaml")
    p = cli(*run_args(runner, path))
    assert p.returncode == 2, p.stderr
    assert p.stderr.startswith(f"{path}: field 'mission.camera.cell_size_m': 0.002 m cells make 20000000 cells of "
                               f"the 20 x 4 m rectangle (mission.rectangle)"), p.stderr
    assert "expected at most 100000 cells: a cell_size_m of at least 0.0284 m" in p.stderr, p.stderr
    assert not runner.runs_dir.exists() or not any(runner.runs_dir.iterdir()), "a run folder was created"


def test_the_default_cell_of_a_huge_rectangle_is_refused_naming_the_rectangle(runner):
    """No cell_size_m: a tenth of the footprint's smaller side at the 2.5 m mapping altitude,
    2 x 2.5 x tan(25 deg) / 10 = 0.2332 m; a 200 x 200 m rectangle is then 858 x 858 cells. The
    smallest cell that fits the budget is 0.633 m (316 x 316 = 99 856 cells)."""
    spec = shipped("poi_survey")
    spec["mission"]["camera"].pop("cell_size_m", None)  # the demo gives 0.1 m
    spec["mission"]["rectangle"].update(length_m=200.0, width_m=200.0)
    with pytest.raises(ScenarioError) as e:
        load_scenario(runner.write(spec, "huge.yaml"))
    assert "field 'mission.rectangle': the default cell (a tenth of the camera footprint's smaller side, " \
           "0.233 m) makes 736164 cells of the 200 x 200 m rectangle" in str(e.value), e.value
    assert "a cell_size_m of at least 0.633 m" in str(e.value), e.value  # sqrt(40000 / 1e5) = 0.632: 317^2 cells


def test_a_cell_at_the_budget_is_accepted(runner):
    spec = shipped("poi_survey")
    spec["mission"]["camera"]["cell_size_m"] = 0.0284  # 705 x 141 = 99 405 cells
    assert load_scenario(runner.write(spec, "at_budget.yaml")).scenario.mission.camera.cell_size_m == 0.0284


def test_a_sweep_with_a_variant_beyond_the_run_cap_runs_none(runner):
    """duration_s=7000000 (81 simulated days: a duration typed in some other unit) in one variant of
    a sweep wrote 1.3 GB without a word. The sweep checks every variant's size as `auvsim run` does
    and starts none of them: beyond a simulated day (CAP_SIMULATED_S) it needs --long-run (100 000 s,
    whose log of a few GB fits this host), and a log larger than the free space is refused in any
    case (7e6 s: about 160 GB of log at 20 Hz)."""
    from auvsim.schema import CAP_SIMULATED_S
    assert CAP_SIMULATED_S < 100_000 < 7_000_000
    p = _sweep(runner, runner.write(good()), "duration_s=1,100000")
    assert p.returncode == 2, p.stderr
    assert "duration_s" in p.stderr and "--long-run" in p.stderr and "--set duration_s=100000" in p.stderr, p.stderr
    assert not runner.runs_dir.exists(), "a sweep folder was created"
    p = _sweep(runner, runner.write(good()), "duration_s=1,7000000")
    assert p.returncode == 2, p.stderr
    assert "--set duration_s=7000000" in p.stderr and ("free" in p.stderr or "--long-run" in p.stderr), p.stderr
    assert not runner.runs_dir.exists(), "a sweep folder was created"


def test_a_sweep_whose_logs_together_do_not_fit_runs_none(runner, monkeypatch):
    """Each variant may fit where the sweep goes while all of them together do not: the sweep adds
    up the variants' estimated logs (auvsim.schema.estimate_run) and refuses before the first."""
    from auvsim import sweep
    from auvsim.schema import estimate_run, load_scenario
    path = runner.write(good())
    one = estimate_run(load_scenario(path)).log_bytes
    free = int(one * 2.5)  # room for two variants' logs, not three
    monkeypatch.setattr(sweep, "free_bytes_at", lambda folder: (free, Path(folder)))
    checked = sweep.check_variants(path, [("seed", [1, 2, 3])])
    problem = sweep.sweep_size_problem(checked, Path(runner.runs_dir), long_run=False)
    assert problem is not None and "3 runs" in problem and "free" in problem, problem
    assert sweep.sweep_size_problem(checked[:2], Path(runner.runs_dir), long_run=False) is None
