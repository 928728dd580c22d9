"""The launcher's stages, each alone with a run context (auvsim/launcher/state.py): the
handshakes, the mission's end, the wrap-up's judgement; the run folder's inputs; the live
recorder's start beside its Rerun import. No process is started: the recorder node runs on LCM's
in-process `memq://` bus."""
from __future__ import annotations

import json
import math
import threading
from pathlib import Path

import pytest
import yaml

from auv import heartbeat_t, nav_t, sim_clock_t
from auvbus.channels import BusConfig
from auvbus.configfile import ConfigError, ConfigFile
from auvsim.launcher.configs import recorder_json
from auvsim.launcher.procs import _Abort
from auvsim.launcher.run_folder import RunOptions, input_files, resolved_yaml
from auvsim.launcher.startup import Handshakes
from auvsim.launcher.state import RunState
from auvsim.launcher.supervision import MissionEnd
from auvsim.schema import load_scenario
from viz import config as recorder_config

REPO = Path(__file__).resolve().parents[2]
SHIPPED = sorted((REPO / "scenarios").glob("*.yaml"))


def _state(tmp_path: Path, name: str = "cs1_sway_100mm.yaml", **options) -> RunState:
    return RunState(load_scenario(REPO / "scenarios" / name), RunOptions(runs_dir=tmp_path, quiet=True, **options))


class FakeBus:
    """handle_timeout hands over what was queued; publish keeps what was sent."""

    def __init__(self) -> None:
        self.queued: list[tuple[str, bytes]] = []
        self.sent: list[str] = []
        self.handlers: dict = {}

    def subscribe(self, channel, handler) -> None:
        self.handlers[channel] = handler

    def publish(self, channel, data) -> None:
        self.sent.append(channel)

    def handle_timeout(self, _ms) -> int:
        n = 0
        while self.queued:
            channel, data = self.queued.pop(0)
            self.handlers[channel](channel, data)
            n += 1
        return n


def _heartbeat(name: str) -> bytes:
    hb = heartbeat_t()
    hb.name, hb.utime, hb.state, hb.status_text = name, -1, heartbeat_t.STATE_STARTING, ""
    return hb.encode()


def test_the_handshakes_meet_a_heartbeat_and_announce_the_run_meanwhile(tmp_path):
    hs = Handshakes(_state(tmp_path))
    bus = FakeBus()
    bus.subscribe("AUV_HEARTBEAT", hs.on_heartbeat)
    bus.queued.append(("AUV_HEARTBEAT", _heartbeat("autopilot")))
    hs.wait(bus, lambda: "autopilot" in hs.heartbeats, 5.0, "the autopilot")
    assert bus.sent == ["AUVSIM_RUN"]  # announced once while waiting (about once a wall second)
    assert hs.heartbeats["autopilot"].state == heartbeat_t.STATE_STARTING


def test_the_handshakes_give_up_at_their_timeout_and_on_a_signal(tmp_path):
    st = _state(tmp_path)
    hs = Handshakes(st)
    with pytest.raises(_Abort, match="timed out after 0 s waiting for the autopilot"):
        hs.wait(FakeBus(), lambda: False, 0.05, "the autopilot", poll_ms=1)
    st.interrupted = "SIGINT"
    with pytest.raises(_Abort, match=r"interrupted by the user \(SIGINT\)"):
        hs.wait(FakeBus(), lambda: False, 5.0, "the autopilot")


def test_the_handshakes_keep_the_newest_navigation_time(tmp_path):
    hs = Handshakes(_state(tmp_path))
    for utime in (2_000_000, 1_000_000):
        m = nav_t()
        m.utime, m.position_ned, m.rpy, m.velocity_body, m.angular_velocity_body = utime, [0.0] * 3, [0.0] * 3, \
            [0.0] * 3, [0.0] * 3
        hs.on_nav("AUV_NAV", m.encode())
    hs.on_nav("AUV_NAV", b"not a message")
    assert hs.nav_utime == 2_000_000


def test_the_mission_end_is_read_from_the_done_file_and_judged(tmp_path):
    st = _state(tmp_path, "poi_survey.yaml")
    mission = MissionEnd(st)
    assert not mission.seen(None) and mission.outcome()[0] == "failed"  # no done file named: no end
    st.done_file = tmp_path / "mission_done.json"
    assert not mission.seen(None)  # not written yet
    st.done_file.write_text(json.dumps({"utime": 5_000_000, "reason": "all POIs imaged",
                                        "pois": [{"id": 1, "failed": False}, {"id": 2, "failed": True}]}))
    assert mission.seen(None)
    status, reason = mission.outcome()
    assert status == "failed" and reason.startswith("mission done, but 1 of 2 POIs failed (2)")


def test_an_external_plant_that_ticks_on_past_the_mission_end_ignored_end_run(tmp_path):
    st = _state(tmp_path, "poi_survey.yaml")
    st.done_file = tmp_path / "mission_done.json"
    st.done_file.write_text(json.dumps({"utime": 1_000_000, "reason": "done", "pois": []}))
    mission = MissionEnd(st)
    assert mission.seen(None)
    period_us = round(st.scenario.clock.control_period_s * 1e6)
    clock = sim_clock_t()
    clock.utime, clock.final_tick = 1_000_000 + period_us, False  # the tick after the end: allowed
    assert not mission.ignored(clock)
    clock.utime = 1_000_000 + 2 * period_us  # one more, and not final: end_run was ignored
    assert mission.ignored(clock) and "did not honour end_run" in mission.ignored_text


def _vehicle_from_resolved(r) -> dict:
    """What the recorder drew with before it had a config of its own: VehicleInfo.from_resolved of
    scenario.resolved.yaml (viz/recording.py), here as plain fields (no Rerun import)."""
    d = yaml.load(resolved_yaml(r), Loader=getattr(yaml, "CSafeLoader", yaml.SafeLoader))  # as safe_load, faster
    hull, env, init = d["vehicle"]["hull"], d["scenario"]["environment"], d["scenario"]["initial_state"]
    camera = (d["scenario"].get("mission") or {}).get("camera")
    if camera is None:
        fov, top = None, math.inf
    else:
        fov = (float(camera["fov_along_deg"]), float(camera["fov_across_deg"]))
        top = (float(camera["max_altitude_m"]) if camera.get("max_altitude_m") is not None else
               1.25 * float(camera["altitude_m"]) if camera.get("altitude_m") is not None else
               1.25 * (float(env["seabed_depth_m"]) - float(camera["depth_m"])) if camera.get("depth_m") is not None
               else math.inf)
    return {"vehicle_name": d["vehicle"]["name"], "hull_length_m": float(hull["length_m"]),
            "hull_diameter_m": float(hull["diameter_m"]),
            "thrusters": tuple((t["name"], tuple(map(float, t["position_body_m"])), tuple(map(float, t["direction_body"])),
                                float(max(t.get("forward_max_n") or 0.0, t.get("backward_max_n") or 0.0)))
                               for t in d["thrusters_resolved"]),
            "seabed_depth_m": float(env["seabed_depth_m"]),
            "initial_position_ned_m": tuple(map(float, init["position_ned_m"])),
            "camera_fov_deg": fov, "camera_max_altitude_m": top, **_mission_from_resolved(d["scenario"]),
            "current": bool(env["current_ned_m_s"][0] or env["current_ned_m_s"][1]
                            or any(row["speed_m_s"] for row in env.get("current_profile") or [])
                            or env.get("current_gauss_markov"))}


def _mission_from_resolved(scenario: dict) -> dict:
    """The mission's part of what the replay draws with (VehicleInfo.from_resolved): hidden targets,
    survey area (heading in radians), swath (the detection's, else the survey's), origin."""
    mission = scenario.get("mission") or {}
    survey = mission.get("survey") or {}
    area = survey.get("area")
    swath = (mission.get("detection") or {}).get("swath_width_m") or survey.get("swath_width_m")
    origin = mission.get("origin") or {}
    return {"hidden_targets": tuple((int(t["id"]), float(t["position_ne_m"][0]), float(t["position_ne_m"][1]))
                                    for t in mission.get("hidden_targets") or []),
            "survey_area": ((float(area["center_ne_m"][0]), float(area["center_ne_m"][1])), float(area["length_m"]),
                            float(area["width_m"]), math.radians(float(area.get("heading_deg", 0.0))))
            if area else None,
            "swath_width_m": float(swath) if swath else None,
            "origin": (float(origin["latitude_deg"]), float(origin["longitude_deg"]))
            if origin.get("latitude_deg") is not None else None}


@pytest.mark.parametrize("path", SHIPPED, ids=lambda p: p.name)
def test_the_run_folder_inputs_and_the_recorder_config_of_every_shipped_scenario(path):
    """scenario.resolved.yaml is written with libyaml's dumper (faster): the same text as PyYAML's
    own dumper gives, so `auvsim finish` and the replay read what they did. The recorder's config
    holds what the recorder read from that file before it had a config of its own."""
    r = load_scenario(path)
    resolved = {"scenario": r.scenario.model_dump(mode="json"), "vehicle": r.vehicle.model_dump(mode="json"),
                "thrusters_resolved": [t.model_dump(mode="json") for t in r.thrusters],
                "source": {"scenario_file": str(r.path), "vehicle_file": str(r.vehicle_path)}}
    assert resolved_yaml(r) == yaml.safe_dump(resolved, sort_keys=False)
    assert {"scenario.resolved.yaml", "plant_config.json", "recorder.json"} <= set(input_files(r))
    data = json.loads(json.dumps(recorder_json(r), indent=2))  # through the file, as the recorder reads it
    cfg = recorder_config.recorder_config(ConfigFile(data, "recorder.json"))
    got = {"vehicle_name": cfg.vehicle_name, "hull_length_m": cfg.hull_length_m,
           "hull_diameter_m": cfg.hull_diameter_m,
           "thrusters": tuple((t.name, t.position_body_m, t.direction_body, t.max_thrust_n) for t in cfg.thrusters),
           "seabed_depth_m": cfg.seabed_depth_m, "initial_position_ned_m": cfg.initial_position_ned_m,
           "camera_fov_deg": cfg.camera_fov_deg, "camera_max_altitude_m": cfg.camera_max_altitude_m,
           "hidden_targets": cfg.hidden_targets, "survey_area": cfg.survey_area, "swath_width_m": cfg.swath_width_m,
           "origin": cfg.origin, "current": cfg.current}
    assert got == _vehicle_from_resolved(r)


def test_a_bad_recorder_config_is_refused_by_file_and_key(tmp_path):
    data = recorder_json(load_scenario(REPO / "scenarios" / "poi_survey.yaml"))
    data["thrusters"][0]["max_thrust_n"] = "56 N"
    path = tmp_path / "recorder.json"
    path.write_text(json.dumps(data))
    with pytest.raises(ConfigError, match=r"recorder.json: thrusters\[0\].max_thrust_n: expected a finite number"):
        recorder_config.read(str(path))
    data["thrusters"][0]["max_thrust_n"] = 56.0
    for key, value, message in (
            ("origin", {"latitude_deg": 95.0, "longitude_deg": 0.0},
             r"recorder.json: origin.latitude_deg: expected degrees in \[-90, 90\], got a number 95.0"),
            ("survey_area", {"center_ne_m": [1.0], "length_m": 1.0, "width_m": 1.0, "heading_rad": 0.0},
             r"recorder.json: survey_area.center_ne_m: expected a list of 2 finite numbers"),
            ("hidden_targets", [{"id": "T1", "position_ne_m": [1.0, 2.0]}],
             r"recorder.json: hidden_targets\[0\].id: expected an integer"),
            ("swath_width_m", -8.0, r"recorder.json: swath_width_m: expected null or a width > 0 m")):
        path.write_text(json.dumps(dict(data, **{key: value})))
        with pytest.raises(ConfigError, match=message):
            recorder_config.read(str(path))
    data["colour"] = "red"
    path.write_text(json.dumps(data))
    with pytest.raises(ConfigError, match="unknown key.*colour"):
        recorder_config.read(str(path))


class FakeRecorder:
    def __init__(self) -> None:
        self.got: list[tuple[str, int]] = []
        self.messages: dict[str, int] = {}
        self.closed = False

    def on_message(self, channel: str, msg) -> None:
        self.got.append((channel, msg.utime))

    def flush(self) -> None:
        pass

    def close(self) -> None:
        self.closed = True


def _nav(utime: int) -> nav_t:
    m = nav_t()
    m.utime, m.valid, m.depth, m.altitude = utime, 0, 2.0, 18.0
    m.position_ned, m.rpy, m.velocity_body, m.angular_velocity_body = [0.0] * 3, [0.0] * 3, [0.0] * 3, [0.0] * 3
    return m


def test_the_live_recorder_records_what_came_while_its_recorder_was_built():
    """The recorder node is on the bus before its Recorder exists (Rerun is imported in a thread
    of its own): the messages before it is ready are recorded once it is, in their order, then the
    later ones; closing waits for a recorder still being built."""
    from viz.node import RecorderNode, RecorderStart
    release = threading.Event()
    fake = FakeRecorder()

    def make() -> FakeRecorder:
        assert release.wait(10.0)
        return fake
    node = RecorderNode(RecorderStart(make), BusConfig("memq://"))
    lc = node.participant.lc

    def send(utime: int) -> None:
        lc.publish("AUV_NAV", _nav(utime).encode())
        while lc.handle_timeout(0) > 0:
            pass
    send(1)
    send(2)
    assert node.recorder is None and fake.got == []
    release.set()
    node._start._thread.join(10.0)
    send(3)
    assert fake.got == [("AUV_NAV", 1), ("AUV_NAV", 2), ("AUV_NAV", 3)]
    node.close()
    assert fake.closed

    release2 = threading.Event()
    late = FakeRecorder()
    node = RecorderNode(RecorderStart(lambda: (release2.wait(10.0), late)[1]), BusConfig("memq://"))
    lc = node.participant.lc
    lc.publish("AUV_NAV", _nav(7).encode())
    while lc.handle_timeout(0) > 0:
        pass
    threading.Timer(0.05, release2.set).start()
    node.close()  # waits for the recorder, records what came, closes it
    assert late.got == [("AUV_NAV", 7)] and late.closed


def test_run_scenario_refuses_what_is_neither_a_file_nor_a_resolved_scenario():
    import auvsim
    with pytest.raises(TypeError, match="expected a scenario file .* or an auvsim.schema.ResolvedScenario, got dict"):
        auvsim.run_scenario({"name": "x"})
