"""What `auvsim identify` prints and draws (auvsim/identify/run.py's report, plots.py): the
effective value and the vehicle file's beside each other, a unit on every row, the held-out
comparison against the sensor's noise, the per-DOF figure's axis and legend. The fit itself is
tests/unit/test_identify.py's."""
from __future__ import annotations

import math

import numpy as np
import pytest
import yaml

from auvsim.identify.fit import DofFit, Estimate
from auvsim.identify.model import VehicleModel
from auvsim.identify.overlay import overlay_mapping
from auvsim.identify.run import IdentifyResult, Validation, noise_verdict, report_text, sensor_noise_std

from test_identify import _thruster

# The tested Gavia's sway (thesis table 5.5): rigid mass 63 kg, tuner 0.45 on the quadratic damping.
TUNER = 0.45


def _vehicle() -> VehicleModel:
    return VehicleModel(name="synthetic", mass_kg=63.0, inertia_kgm2=(0.315, 28.5, 28.5),
                        added_mass=(0.05, 59.6, 59.6, 0.0, 13.3, 13.3),
                        linear_damping=(9.0, 12.0, 12.0, 1.0, 12.0, 12.0),
                        quadratic_damping=(0.0, 123.9 * TUNER, 123.9 * TUNER, 0.0, 22.5, 22.5),
                        tuner=(0.0, TUNER, TUNER, 1.0, 1.5, 1.5), net_buoyancy_n=0.0, thrusters=(_thruster(),))


def _sway_fit() -> DofFit:
    est = {"inertia": Estimate("inertia", 122.5, 0.327, 126.0, "kg"),
           "linear": Estimate("linear", 12.107, 0.224, 12.1, "kg/s"),
           "quadratic": Estimate("quadratic", 55.641, 0.491, 55.668, "kg/m")}
    return DofFit(dof="sway", estimates=est, correlation=np.eye(3), fitted=list(est), singular_values=np.ones(3),
                  condition=1.0, not_separated=[], rms_residual=0.01, n_samples=100)


def _result(validations=()) -> IdentifyResult:
    fits = {"sway": _sway_fit()}
    overlay, notes = overlay_mapping(fits, [], _vehicle(), {})
    return IdentifyResult(vehicle=_vehicle(), vehicle_source="v.yaml", logs=["a"],
                          excitation={"a": dict.fromkeys(("surge", "sway", "heave", "yaw"), 0.0)}, fits=fits,
                          lags=[], notes=[], overlay=overlay, overlay_notes=notes, overlay_text="",
                          validations=list(validations))


def _row(text: str, name: str) -> str:
    return next(line for line in text.splitlines() if line.strip().startswith(name + " "))


def test_the_report_gives_the_effective_value_and_the_vehicle_files_as_the_overlay_writes_it():
    """Effective quadratic 55.641 +- 0.491 kg/m over the tuner 0.45: 123.647 +- 1.1 in the vehicle
    file, the number the overlay holds."""
    r = _result()
    text = report_text(r)
    assert "effective" in text and "in the vehicle file" in text
    quadratic = _row(text, "quadratic").split()
    assert quadratic[1:3] == ["55.641", "0.491"]
    in_file = float(quadratic[3])
    assert in_file == pytest.approx(55.641 / TUNER, abs=1e-3)
    assert quadratic[3] == f"{r.overlay['damping']['sway']['quadratic']:.6g}"  # as the overlay's YAML writes it
    assert quadratic[5] == f"{0.491 / TUNER:.2g}" and "kg/m" in quadratic
    linear = _row(text, "linear").split()
    assert linear[1] == "12.107" and float(linear[3]) == pytest.approx(12.107) and "kg/s" in linear
    from auvsim.identify.run import report_json
    estimates = report_json(r)["dofs"]["sway"]["estimates"]
    assert estimates["quadratic"]["in_vehicle_file"] == pytest.approx(55.641 / TUNER)
    assert estimates["quadratic"]["value"] == 55.641 and estimates["inertia"]["in_vehicle_file"] is None
    added = _row(text, "added mass")
    assert " kg " in added and "59.5" in added  # 122.5 kg minus the rigid 63 kg
    for name in ("inertia", "linear", "quadratic", "added mass"):  # a unit on every row
        assert any(u in _row(text, name).split() for u in ("kg", "kg/s", "kg/m")), name


def _val(rms: float, noise, source="measured") -> Validation:
    return Validation("held.lcmlog", "sway", rms, 2 * rms, "m/s", noise_std=noise, velocity_source=source)


def test_the_held_out_error_is_read_against_the_sensors_noise():
    """A perfect model's RMS against measured velocity is the sensor's noise (0.01 m/s, a DVL's):
    0.0102 is within it, 0.03 three times it."""
    assert noise_verdict(_val(0.0102, 0.01)).startswith("within the noise")
    assert noise_verdict(_val(0.03, 0.01)).startswith("3 times the noise")
    assert "not known" in noise_verdict(_val(0.03, None))
    assert "noiseless" in noise_verdict(_val(0.03, 0.0))
    assert "differentiated" in noise_verdict(_val(0.03, 0.01, "differentiated"))
    r = _result([_val(0.0102, 0.01)])
    assert "identified 0.0102 m/s, starting vehicle 0.0204 m/s; within the noise" in report_text(r)


def test_the_noise_floor_is_the_noise_and_the_quantizer_in_quadrature(tmp_path):
    """A uniform quantization error of step q has std q / sqrt(12)."""
    sensors = {"velocity": {"noise_std_m_s": 0.01, "resolution_m_s": 0.02},
               "angular_velocity": {"noise_std_deg_s": 0.2}}
    (tmp_path / "scenario.resolved.yaml").write_text(yaml.safe_dump({"scenario": {"sensors": sensors}}))
    assert sensor_noise_std(tmp_path, "sway") == pytest.approx(math.hypot(0.01, 0.02 / math.sqrt(12.0)))
    assert sensor_noise_std(tmp_path, "yaw") == pytest.approx(math.radians(0.2))
    assert sensor_noise_std(None, "sway") is None


def test_the_figure_names_the_quantity_and_keeps_the_legend_off_the_data():
    import matplotlib.pyplot as plt

    from auvsim.identify.plots import figure
    r = _result()
    f = r.fits["sway"]
    t = np.linspace(0.0, 10.0, 101)
    f.times, f.measured, f.predicted, f.sources = [t], [np.sin(t)], [np.sin(t)], ["run/bus.lcmlog"]
    fig = figure(r, "sway")
    try:
        fig.canvas.draw()
        (ax,) = fig.axes
        assert ax.get_ylabel() == "sway velocity [m/s]"
        assert ax.get_legend().get_window_extent().x0 >= ax.get_window_extent().x1
    finally:
        plt.close(fig)
