"""A net buoyancy no hull can have is refused before anything starts. Buoyancy is B = rho g V with
V the water the hull displaces, so B >= 0, and V is at most the cylinder L x D around the hull
(auvsim.hull.cylinder_volume_m3): B - W lies between -m g and rho g pi/4 L D^2 - m g. The bounds
below are those closed forms, worked out here from the vehicle file's numbers."""
from __future__ import annotations

import math
from pathlib import Path

import pytest
import yaml

from auvsim.schema import ScenarioError, load_scenario
from auvsim.schema.loading import load_vehicle

ROOT = Path(__file__).resolve().parents[2]
GAVIA = ROOT / "vehicles" / "gavia_tested.yaml"
M_KG, L_M, D_M = 63.0, 2.3, 0.2  # vehicles/gavia_tested.yaml (thesis table 5.3, ch. 5)


def bounds_n(rho_kg_m3: float, g_m_s2: float) -> tuple[float, float]:
    """(-m g, rho g pi/4 L D^2 - m g) of gavia_tested."""
    weight_n = M_KG * g_m_s2
    return -weight_n, rho_kg_m3 * g_m_s2 * math.pi / 4.0 * L_M * D_M ** 2 - weight_n


def write(tmp_path: Path, net_buoyancy_n: float, environment: dict | None = None) -> Path:
    spec = {"name": "buoyancy", "duration_s": 5.0, "vehicle": {"file": str(GAVIA),
                                                               "overrides": {"net_buoyancy_n": net_buoyancy_n}},
            "processes": {"commander": "none"}, "environment": environment or {}}
    path = tmp_path / "buoyancy.yaml"
    path.write_text(yaml.safe_dump(spec))
    return path


def test_the_reported_buoyancy_is_refused_with_the_file_the_field_and_the_range(tmp_path):
    """-1e9 N (a user's report: it passed validation and the plant went unstable at its first step)."""
    low, high = bounds_n(1000.0, 9.81)  # -618.03 N, 90.8 N
    path = write(tmp_path, -1.0e9)
    with pytest.raises(ScenarioError) as e:
        load_scenario(path)
    text = str(e.value)
    assert text.startswith(f"{path}: field 'vehicle.overrides.net_buoyancy_n': -1e+09 N"), text
    assert f"expected {low:.4g} to {high:.4g} N" in text, text
    assert "-m g" in text and "mass_kg 63 kg" in text and "g = 9.81 m/s^2" in text, text
    assert "pi/4 L D^2" in text and "rho = 1000 kg/m^3" in text, text
    assert str(GAVIA) in text, text  # the vehicle file the override is merged over


@pytest.mark.parametrize("rho, g", [(1000.0, 9.81), (1025.0, 9.81), (1300.0, 3.71)])
def test_the_bounds_are_the_closed_forms_in_the_scenarios_water_and_gravity(tmp_path, rho, g):
    """Each bound itself is accepted (B = 0: the weight alone; B: the whole cylinder's water), a
    newton beyond it is refused; the water and the gravity are the scenario's."""
    env = {"water_density_kg_m3": rho, "gravity_m_s2": g}
    low, high = bounds_n(rho, g)
    for ok in (low, high, 0.5 * (low + high)):
        assert load_scenario(write(tmp_path, ok, env)).vehicle.net_buoyancy_n == ok
    for bad in (low - 1.0, high + 1.0):
        with pytest.raises(ScenarioError) as e:
            load_scenario(write(tmp_path, bad, env))
        assert "field 'vehicle.overrides.net_buoyancy_n'" in str(e.value), e.value
        assert f"expected {low:.4g} to {high:.4g} N" in str(e.value), e.value
        assert f"rho = {rho:g} kg/m^3" in str(e.value) and f"g = {g:g} m/s^2" in str(e.value), e.value


def test_a_vehicle_file_alone_is_checked_in_fresh_water_and_standard_gravity(tmp_path):
    low, high = bounds_n(1000.0, 9.81)
    path = tmp_path / "sinker.yaml"
    path.write_text(GAVIA.read_text().replace("net_buoyancy_n: 0.0", "net_buoyancy_n: -700.0", 1))
    with pytest.raises(ScenarioError) as e:
        load_vehicle(path)
    text = str(e.value)
    assert text.startswith(f"{path}: field 'net_buoyancy_n': -700 N"), text
    assert f"expected {low:.4g} to {high:.4g} N" in text and "a vehicle file alone" in text, text


def test_every_shipped_vehicle_and_scenario_is_within_the_range():
    for path in sorted((ROOT / "vehicles").glob("*.yaml")):
        load_vehicle(path)
    for path in sorted((ROOT / "scenarios").glob("*.yaml")):
        load_scenario(path)


def test_a_scenarios_vehicle_stays_checked_in_the_scenarios_water(tmp_path):
    """The resolved scenario holds the vehicle and pydantic runs its checks again there, without
    the water: a mass only brine allows, 160 kg against gavia_tested's cylinder of 72.3 kg in fresh
    water (at most twice: 144.5 kg) and 93.9 kg at 1300 kg/m^3 (187.9 kg), was refused in fresh
    water there. It sinks: its net buoyancy is at most 921.5 - 160 g = -648.1 N."""
    path = write(tmp_path, -700.0, {"water_density_kg_m3": 1300.0})
    spec = yaml.safe_load(path.read_text())
    spec["vehicle"]["overrides"]["mass_kg"] = 160.0
    path.write_text(yaml.safe_dump(spec))
    assert load_scenario(path).vehicle.mass_kg == 160.0
