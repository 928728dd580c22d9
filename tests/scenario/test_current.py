"""Water that moves, end to end: a Gauss-Markov current in a scenario reaches the plant, and the
truth log (AUV_STATE.current_ned) carries a current with the process's closed-form statistics
at two control periods; the water-relative velocity in the log is the velocity over ground less
that current. Expected values are the closed forms of docs/physics.md (Current), never output."""
from __future__ import annotations

import math

import numpy as np
import pytest

from conftest import scenario

MEAN_M_S, STD_M_S, MU_PER_S = 0.25, 0.05, 2.0   # correlation time 0.5 s: 400 of them in 200 s
DURATION_S = 200.0


def ar1_bounds(n: int, a: float, lags: list[int]) -> tuple[float, float, list[float]]:
    """4 standard errors of the sample mean, variance and autocorrelations of n samples of a
    stationary AR(1) with coefficient a (the process sampled every control period T, a = e^(-mu T)):
    SE(mean)^2 = sigma^2 (1 + a) / (n (1 - a)), SE(var)^2 = 2 sigma^4 (1 + a^2) / (n (1 - a^2)),
    SE(rho_k)^2 = ((1 + a^2)(1 - a^2k) / (1 - a^2) - 2 k a^2k) / n (Bartlett)."""
    mean = 4 * math.sqrt(STD_M_S ** 2 * (1 + a) / (n * (1 - a)))
    var = 4 * math.sqrt(2 * STD_M_S ** 4 * (1 + a * a) / (n * (1 - a * a)))
    rho = [4 * math.sqrt(((1 + a * a) * (1 - a ** (2 * k)) / (1 - a * a) - 2 * k * a ** (2 * k)) / n) for k in lags]
    return mean, var, rho


# (control period, physics step): the process is drawn every physics step, the log has it every
# control period; both differ between the two runs.
@pytest.mark.parametrize("control_period_s, physics_timestep_s", [(0.01, 0.005), (0.1, 0.01)])
def test_truth_log_carries_a_gauss_markov_current(runner, control_period_s, physics_timestep_s):
    """Speed mean 0.25 m/s, sigma 0.05 m/s, mu 2 1/s, direction fixed at north (sigma 0): the
    current's north component is the speed process. Over 200 s its mean, variance and
    autocorrelation at 0.2, 0.5 and 1 s match E = 0.25, Var = 0.0025, rho = e^(-mu tau) within 4
    standard errors of an AR(1) sample (ar1_bounds); east and down stay 0."""
    spec = scenario("gauss_markov_current", DURATION_S, control_period_s=control_period_s,
                    physics_timestep_s=physics_timestep_s)
    spec["environment"]["current_gauss_markov"] = {
        "speed": {"mean_m_s": MEAN_M_S, "std_m_s": STD_M_S, "mu_per_s": MU_PER_S},
        "direction": {"mean_deg": 0.0, "std_deg": 0.0, "mu_per_s": 1.0}}
    run = runner.run(spec, timeout_s=240.0)
    states = run.states
    current = np.array([s.current_ned for s in states])
    assert np.all(current[:, 1:] == 0.0)
    north = current[:, 0]
    n = len(north)
    assert n == round(DURATION_S / control_period_s) + 1
    taus = [0.2, 0.5, 1.0]
    lags = [round(tau / control_period_s) for tau in taus]
    b_mean, b_var, b_rho = ar1_bounds(n, math.exp(-MU_PER_S * control_period_s), lags)
    mean, var = north.mean(), north.var()
    print(f"T {control_period_s} s: n {n}, mean {mean:.5f} (+-{b_mean:.5f}), var {var:.3e} (+-{b_var:.1e})")
    assert mean == pytest.approx(MEAN_M_S, abs=b_mean)
    assert var == pytest.approx(STD_M_S ** 2, abs=b_var)
    d = north - mean
    for tau, k, bound in zip(taus, lags, b_rho):
        rho = float(np.dot(d[:-k], d[k:]) / n / var)
        print(f"  rho({tau} s) {rho:.4f}, closed form {math.exp(-MU_PER_S * tau):.4f} (+-{bound:.4f})")
        assert rho == pytest.approx(math.exp(-MU_PER_S * tau), abs=bound), f"rho({tau} s)"
    # The water-relative velocity is the velocity over ground less the current, in the body frame.
    for s in states[:: max(1, len(states) // 200)]:
        w, x, y, z = s.quat_wxyz_ned_body
        r = np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
                      [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
                      [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)]])
        expected = np.array(s.velocity_body) - r.T @ np.array(s.current_ned)
        assert np.allclose(s.velocity_water_body, expected, atol=1e-9)
