"""The thrusters' lag from their commands and measured thrust (pure).

AUV_THRUSTER_STATE gives, per control tick, the command applied over the tick just ended and the
thrust at its end. Through the vehicle's static curve the command is the lag's input; the plant
advances the lag exactly for a held input (docs/physics.md, *Thrusters*), so over a tick of h
seconds a first-order lag is T_k = a T_(k-1) + (1 - a) T_static,k with a = exp(-h / T): linear
least squares in a. A second-order lag (omega_n, zeta) is fitted by simulating it
(scipy.optimize.least_squares). Thrusters sharing a model are fitted together.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from auvsim.identify.fit import Z95
from auvsim.identify.model import ThrusterModel, VehicleModel
from auvsim.identify.series import LogSeries, lagged_thrust

MIN_ACTIVE_N = 0.5  # a thruster whose measured thrust stays below this [N] in every log was not used


@dataclass
class LagEstimate:
    group: str                     # the thruster model's name (or the thruster's, without one)
    thrusters: list[str]
    lag_type: str                  # as the vehicle file's: first_order | second_order
    values: dict[str, float]       # time_constant_s | omega_n_rad_s, zeta
    ci95: dict[str, float]
    vehicle: dict[str, float]      # the starting vehicle's values
    rms_n: float                   # RMS of the thrust residual [N]
    note: str = ""

    def identified(self, limit: float = 0.10) -> bool:
        return all(math.isfinite(self.ci95[k]) and self.ci95[k] <= limit * abs(v) for k, v in self.values.items())


def _groups(vehicle: VehicleModel) -> dict[str, list[int]]:
    out: dict[str, list[int]] = {}
    for i, t in enumerate(vehicle.thrusters):
        out.setdefault(t.model or t.name, []).append(i)
    return out


def fit_lags(series: list[LogSeries], vehicle: VehicleModel) -> tuple[list[LagEstimate], list[str]]:
    """Lag estimates of the thruster groups the logs use, and notes on those not fitted."""
    notes: list[str] = []
    if not all(s.thrust_measured for s in series):
        return [], ["a log has no measured thrust (AUV_THRUSTER_STATE): the thrust is the commands through the "
                    "vehicle file's curves; a first-order lag the thrusters of a DOF share is fitted with its "
                    "trajectory, any other lag is the vehicle file's"]
    out = []
    for group, idx in _groups(vehicle).items():
        used = [i for i in idx if any(np.max(np.abs(s.thrust_n[:, i])) > MIN_ACTIVE_N for s in series)]
        if not used:
            continue
        tm = vehicle.thrusters[used[0]]
        names = [vehicle.thrusters[i].name for i in used]
        if tm.lag_type == "none":
            notes.append(f"{group}: the vehicle file gives no lag; not fitted")
            continue
        if tm.lag_type == "first_order":
            out.append(_first_order(group, names, tm, [(s, i) for s in series for i in used]))
        else:
            out.append(_second_order(group, names, tm, [(s, i) for s in series for i in used]))
    return out, notes


def _first_order(group: str, names: list[str], tm: ThrusterModel, data: list[tuple[LogSeries, int]]) -> LagEstimate:
    xs, ys, hs = [], [], []
    for s, i in data:
        static = tm.static_thrust_n(s.command[:, i])
        thrust = s.thrust_n[:, i]
        xs.append(thrust[:-1] - static[1:])
        ys.append(thrust[1:] - static[1:])
        hs.append(np.diff(s.t_s))
    x, y, h = np.concatenate(xs), np.concatenate(ys), np.concatenate(hs)
    dt = float(np.median(h))
    keep = np.abs(h - dt) < 1e-6 * max(dt, 1.0)   # one tick length: the regression is in a = exp(-h / T)
    x, y = x[keep], y[keep]
    sxx = float(x @ x)
    if sxx <= 0.0:
        return LagEstimate(group, names, "first_order", {"time_constant_s": tm.time_constant_s},
                           {"time_constant_s": math.inf}, {"time_constant_s": tm.time_constant_s}, 0.0,
                           "the thrust never moved: no step to see the lag in")
    a = float(x @ y) / sxx
    r = y - a * x
    s2 = float(r @ r) / max(len(x) - 1, 1)
    sa = math.sqrt(s2 / sxx)
    a = min(max(a, 1e-9), 1.0 - 1e-12)
    tau = -dt / math.log(a)
    dtau = dt / (a * math.log(a) ** 2) * sa     # delta method
    return LagEstimate(group, names, "first_order", {"time_constant_s": tau}, {"time_constant_s": Z95 * dtau},
                       {"time_constant_s": tm.time_constant_s}, float(math.sqrt(np.mean(r ** 2))))


def _second_order(group: str, names: list[str], tm: ThrusterModel,
                  data: list[tuple[LogSeries, int]]) -> LagEstimate:
    from dataclasses import replace

    from scipy.optimize import least_squares
    meas = np.concatenate([s.thrust_n[:, i] for s, i in data])

    def residual(x: np.ndarray) -> np.ndarray:
        m = replace(tm, omega_n_rad_s=float(x[0]), zeta=float(x[1]))
        return np.concatenate([lagged_thrust(m, s.t_s, s.command[:, i]) for s, i in data]) - meas

    x0 = np.array([tm.omega_n_rad_s, tm.zeta])
    res = least_squares(residual, x0, bounds=([1e-3, 0.05], [100.0, 10.0]), x_scale=x0, xtol=1e-12, ftol=1e-12)
    s2 = float(res.fun @ res.fun) / max(len(meas) - 2, 1)
    cov = s2 * np.linalg.pinv(res.jac.T @ res.jac)
    ci = Z95 * np.sqrt(np.clip(np.diag(cov), 0.0, None))
    return LagEstimate(group, names, "second_order", {"omega_n_rad_s": float(res.x[0]), "zeta": float(res.x[1])},
                       {"omega_n_rad_s": float(ci[0]), "zeta": float(ci[1])},
                       {"omega_n_rad_s": tm.omega_n_rad_s, "zeta": tm.zeta}, float(math.sqrt(np.mean(res.fun ** 2))))
