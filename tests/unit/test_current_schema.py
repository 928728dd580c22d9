"""The scenario's varying current (environment.current_profile, current_gauss_markov): the
fields, their checks (mu > 0, sigma >= 0, depths increasing, finite numbers, limits around the
mean) with errors naming the field, and what the plant is given (SI units, radians)."""
from __future__ import annotations

import math
from pathlib import Path

import pytest
import yaml

from auvsim.schema import ScenarioError, load_scenario
from auvsim.schema.plant_config import plant_config_json

ROOT = Path(__file__).resolve().parents[2]

GM = {"speed": {"mean_m_s": 0.1, "std_m_s": 0.02, "mu_per_s": 0.01, "min_m_s": 0.0},
      "direction": {"mean_deg": 90.0, "std_deg": 10.0, "mu_per_s": 0.005}}
PROFILE = [{"depth_m": 0.0, "speed_m_s": 0.2, "direction_deg": 45.0},
           {"depth_m": 20.0, "speed_m_s": 0.05, "direction_deg": 90.0}]


def write(tmp_path: Path, environment: dict) -> Path:
    spec = {"name": "current", "duration_s": 5.0, "vehicle": {"file": str(ROOT / "vehicles" / "gavia_tested.yaml")},
            "processes": {"commander": "none"}, "environment": environment}
    path = tmp_path / "current.yaml"
    path.write_text(yaml.safe_dump(spec))
    return path


def test_plant_gets_the_current_in_si(tmp_path):
    r = load_scenario(write(tmp_path, {"current_ned_m_s": [0.0, 0.1, 0.0], "current_profile": PROFILE,
                                       "current_gauss_markov": GM}))
    env = plant_config_json(r)["environment"]
    assert env["current_ned_m_s"] == [0.0, 0.1, 0.0]
    assert env["current_profile"] == [{"depth_m": 0.0, "speed_m_s": 0.2, "direction_rad": math.radians(45.0)},
                                      {"depth_m": 20.0, "speed_m_s": 0.05, "direction_rad": math.radians(90.0)}]
    assert env["current_gauss_markov"] == {
        "speed": {"mean_m_s": 0.1, "std_m_s": 0.02, "mu_per_s": 0.01, "min_m_s": 0.0, "max_m_s": None},
        "direction": {"mean_rad": math.radians(90.0), "std_rad": math.radians(10.0), "mu_per_s": 0.005,
                      "min_rad": None, "max_rad": None}}


def test_without_them_the_constant_current_is_all(tmp_path):
    """The old constant current keeps working unchanged: the new keys are null for the plant."""
    env = plant_config_json(load_scenario(write(tmp_path, {"current_ned_m_s": [0.1, 0.0, 0.0]})))["environment"]
    assert env["current_ned_m_s"] == [0.1, 0.0, 0.0]
    assert env["current_profile"] is None and env["current_gauss_markov"] is None


def with_gm(part: str, key: str, value) -> dict:
    gm = {k: dict(v) for k, v in GM.items()}
    gm[part][key] = value
    return {"current_gauss_markov": gm}


@pytest.mark.parametrize("environment, field, words", [
    (with_gm("speed", "mu_per_s", 0.0), "environment.current_gauss_markov.speed.mu_per_s", "greater than 0"),
    (with_gm("direction", "mu_per_s", -1.0), "environment.current_gauss_markov.direction.mu_per_s", "greater than 0"),
    (with_gm("speed", "std_m_s", -0.01), "environment.current_gauss_markov.speed.std_m_s", "greater than or equal"),
    (with_gm("speed", "min_m_s", 0.2), "environment.current_gauss_markov.speed.min_m_s", "at or below mean_m_s"),
    (with_gm("direction", "max_deg", 45.0), "environment.current_gauss_markov.direction.max_deg", "at or above"),
    (with_gm("direction", "mean_deg", 400.0), "environment.current_gauss_markov.direction.mean_deg", "within -360"),
    (with_gm("speed", "mean_m_s", float("nan")), "environment.current_gauss_markov.speed.mean_m_s", "finite"),
    ({"current_gauss_markov": {"speed": GM["speed"]}}, "environment.current_gauss_markov.direction", "required"),
    ({"current_profile": [PROFILE[1], PROFILE[0]]}, "environment.current_profile.1.depth_m", "strictly increasing"),
    ({"current_profile": [PROFILE[0], dict(PROFILE[0])]}, "environment.current_profile.1.depth_m",
     "strictly increasing"),
    ({"current_profile": []}, "environment.current_profile", "at least one row"),
    ({"current_profile": [dict(PROFILE[0], speed_m_s=-0.1)]}, "environment.current_profile.0.speed_m_s",
     "greater than or equal"),
    ({"current_profile": [dict(PROFILE[0], depth_m=float("inf"))]}, "environment.current_profile.0.depth_m",
     "finite"),
])
def test_bad_currents_are_refused_by_name(tmp_path, environment, field, words):
    with pytest.raises(ScenarioError) as e:
        load_scenario(write(tmp_path, environment))
    text = str(e.value)
    assert "current.yaml" in text and field in text and words in text, text
