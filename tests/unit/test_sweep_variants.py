"""auvsim sweep's variants: one scenario mapping per combination of --set values, each named and
described after its values (the summary plot's title), the vehicle file made absolute."""
from pathlib import Path

from auvsim.sweep import parse_set, variants

REPO = Path(__file__).resolve().parents[2]


def test_every_combination_is_a_variant_named_and_described_by_its_values():
    scenario = REPO / "scenarios" / "cs3_buoyancy_0.yaml"
    sets = [parse_set("vehicle.overrides.net_buoyancy_n=0,10"), parse_set("autopilot.dofs.heave.kp=60,90")]
    out = variants(scenario, sets)
    assert [combo for combo, _ in out] == [
        {"vehicle.overrides.net_buoyancy_n": b, "autopilot.dofs.heave.kp": kp} for b in (0, 10) for kp in (60, 90)]
    for i, (combo, data) in enumerate(out):
        assert data["name"] == f"cs3_buoyancy_0-{i:02d}"
        assert data["vehicle"]["overrides"]["net_buoyancy_n"] == combo["vehicle.overrides.net_buoyancy_n"]
        assert data["autopilot"]["dofs"]["heave"]["kp"] == combo["autopilot.dofs.heave.kp"]
        assert data["description"].endswith(
            f"[sweep: vehicle.overrides.net_buoyancy_n={combo['vehicle.overrides.net_buoyancy_n']} "
            f"autopilot.dofs.heave.kp={combo['autopilot.dofs.heave.kp']}]")
        assert Path(data["vehicle"]["file"]).is_absolute() and Path(data["vehicle"]["file"]).exists()
