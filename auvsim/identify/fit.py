"""Per-DOF identification: start values by least squares on the equation of motion, then a bounded
fit of the simulated velocity to the logs (scipy.optimize.least_squares), with the statistics of
the fit: confidence intervals from its Jacobian (cov = s^2 (J^T J)^-1), correlations, the singular
values of the relatively scaled Jacobian and the residuals (pure: series in, numbers out).

A pair of parameters whose estimates correlate beyond CORRELATION_LIMIT is reported as not
separated by the logs. For the damping pair (linear, quadratic), that happens when the logs hold
one speed only (one step size): then the quadratic term is held at the starting vehicle's value
and only the linear one is fitted, so the overlay does not carry a confident wrong split.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Optional

import numpy as np

from auvsim.identify.model import DOF_INDEX, VehicleModel, equation_error, simulate_velocity
from auvsim.identify.series import LogSeries, dof_acceleration, first_velocity, interval_thrust

# |correlation| of two estimates beyond which the logs do not tell them apart. Two parameters that
# correlate at 0.99 leave a combination 1/sqrt(1 - 0.99^2) = 7 times better known than either:
# the logs measure the combination, not the two.
CORRELATION_LIMIT = 0.99
# A parameter is identified when its 95 % interval is within this fraction of its value (the net
# buoyancy, which may be 0, also when within NET_BUOYANCY_CI_LIMIT_N).
RELATIVE_CI_LIMIT = 0.10
NET_BUOYANCY_CI_LIMIT_N = 0.5
Z95 = 1.959964  # two-sided 95 % quantile of the standard normal


@dataclass
class Estimate:
    name: str            # inertia | linear | quadratic | net_buoyancy_n
    value: float
    ci95: float          # half-width of the 95 % interval (nan when fixed)
    start: float         # the equation-error start value
    unit: str
    fixed: bool = False  # held at the starting vehicle's value (not fitted)
    note: str = ""
    conditional: bool = False  # fitted with a parameter it is not separated from held: not identified

    @property
    def relative_ci(self) -> float:
        return self.ci95 / abs(self.value) if self.value else math.inf

    @property
    def identified(self) -> bool:
        if self.fixed or self.conditional or not math.isfinite(self.ci95):
            return False
        return self.relative_ci <= RELATIVE_CI_LIMIT or (self.name == "net_buoyancy_n"
                                                         and self.ci95 <= NET_BUOYANCY_CI_LIMIT_N)


@dataclass
class DofFit:
    dof: str
    estimates: dict[str, Estimate]
    correlation: np.ndarray                 # between the fitted parameters, in `fitted` order
    fitted: list[str]
    singular_values: np.ndarray             # of the Jacobian with columns scaled by the parameters
    condition: float
    not_separated: list[tuple[str, str, float]]   # pairs with |corr| > CORRELATION_LIMIT (of the full fit)
    rms_residual: float
    n_samples: int
    residuals: list[np.ndarray] = field(default_factory=list)     # per log
    predicted: list[np.ndarray] = field(default_factory=list)
    measured: list[np.ndarray] = field(default_factory=list)
    times: list[np.ndarray] = field(default_factory=list)
    sources: list[str] = field(default_factory=list)
    velocity_sources: list[str] = field(default_factory=list)   # per log: "measured" (DVL, gyro) or "differentiated"
    nfev: int = 0

    def value(self, name: str) -> float:
        return self.estimates[name].value


def _units(dof: str) -> dict[str, str]:
    rot = dof == "yaw"
    return {"inertia": "kg m^2" if rot else "kg", "linear": "kg m^2/s" if rot else "kg/s",
            "quadratic": "kg m^2" if rot else "kg/m", "net_buoyancy_n": "N", LAG: "s"}


LAG = "lag_time_constant_s"  # a first-order lag fitted with the trajectory (logs without measured thrust)


def lag_thrusters(series: list[LogSeries], dof: str, vehicle: VehicleModel) -> list[int]:
    """The thrusters whose lag the DOF's trajectory fit can take on: the logs have no measured thrust,
    the thrusters drive the DOF, and they share one thruster model with a first-order lag."""
    if any(s.thrust_measured for s in series):
        return []
    i = DOF_INDEX[dof]
    idx = [k for k, t in enumerate(vehicle.thrusters) if abs(t.generalized()[i]) > 1e-9
           and any(np.any(s.command[:, k] != 0.0) for s in series)]
    models = {vehicle.thrusters[k].model or vehicle.thrusters[k].name for k in idx}
    if not idx or len(models) != 1 or any(vehicle.thrusters[k].lag_type != "first_order" for k in idx):
        return []
    return idx


def _with_lag(series: list[LogSeries], vehicle: VehicleModel, idx: list[int], tau_s: float):
    """The series' thrust remade from their commands with the thrusters idx lagging tau_s, and the vehicle so."""
    from dataclasses import replace

    from auvsim.identify.series import lagged_thrust
    v = replace(vehicle, thrusters=tuple(replace(t, time_constant_s=tau_s) if k in idx else t
                                         for k, t in enumerate(vehicle.thrusters)))
    gen = np.array([t.generalized() for t in v.thrusters])
    out = []
    for s in series:
        c = replace(s)
        c.thrust_n = s.thrust_n.copy()
        for k in idx:
            c.thrust_n[:, k] = lagged_thrust(v.thrusters[k], s.t_s, s.command[:, k])
        c.tau = c.thrust_n @ gen
        out.append(c)
    return out, v


def _param_names(dof: str) -> list[str]:
    return ["inertia", "linear", "quadratic"] + (["net_buoyancy_n"] if dof == "heave" else [])


def dof_input(s: LogSeries, dof: str, vehicle: VehicleModel) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The DOF's known load at the samples, just after each and at each interval's middle: thruster
    force plus the rigid-body Coriolis load of the measured motion (linear between the samples)."""
    i = DOF_INDEX[dof]
    start, mid = interval_thrust(s, vehicle)
    c = s.coupling[:, i]
    return (s.tau[:, i] + c, start[:, i] + c[:-1], mid[:, i] + 0.5 * (c[:-1] + c[1:]))


def start_values(series: list[LogSeries], dof: str, rigid: float) -> np.ndarray:
    """Equation-error least squares on the filtered velocity and its derivative, clipped into the
    fit's bounds."""
    i = DOF_INDEX[dof]
    v = np.concatenate([s.nu[:, i] for s in series])
    a = np.concatenate([dof_acceleration(s, i) for s in series])
    f = np.concatenate([s.tau[:, i] + s.coupling[:, i] for s in series])
    x, _ = equation_error(v, a, f, with_bias=dof == "heave")
    x[0] = min(max(x[0], 0.6 * rigid), 19.0 * rigid)
    x[1] = max(x[1], 1e-3 * rigid)
    x[2] = max(x[2], 0.0)
    return x


def _simulate(p: dict[str, float], inputs: list, series: list[LogSeries], v0s: list[float]) -> list[np.ndarray]:
    bias = -p.get("net_buoyancy_n", 0.0)
    return [simulate_velocity(s.t_s, f, v0, p["inertia"], p["linear"], p["quadratic"], bias, fs, fm)
            for s, (f, fs, fm), v0 in zip(series, inputs, v0s)]


def fit_dof(series: list[LogSeries], dof: str, vehicle: VehicleModel,
            fix: Optional[dict[str, float]] = None, separate_damping: bool = True) -> DofFit:
    """Fit one DOF to the logs. `fix`: parameters held at given values. When the logs do not
    separate the linear and quadratic damping (|corr| > CORRELATION_LIMIT) and `separate_damping`,
    the fit is repeated with the quadratic term held at the starting vehicle's value."""
    from scipy.optimize import least_squares
    i = DOF_INDEX[dof]
    rigid = vehicle.rigid_inertia(dof)
    names = _param_names(dof)
    units = _units(dof)
    fix = dict(fix or {})
    x0_all = start_values(series, dof, rigid)
    start = dict(zip(names, x0_all))
    lag_idx = lag_thrusters(series, dof, vehicle)
    if lag_idx:
        names.append(LAG)
        start[LAG] = vehicle.thrusters[lag_idx[0]].time_constant_s
    free = [n for n in names if n not in fix]
    lower = {"inertia": 0.5 * rigid, "linear": 0.0, "quadratic": 0.0, "net_buoyancy_n": -np.inf, LAG: 1e-3}
    upper = {"inertia": 20.0 * rigid, "linear": np.inf, "quadratic": np.inf, "net_buoyancy_n": np.inf, LAG: 10.0}
    v0s = [first_velocity(s, i) for s in series]
    meas = [s.nu[:, i] for s in series]
    y = np.concatenate(meas)
    inputs = [dof_input(s, dof, vehicle) for s in series]

    def params(x: np.ndarray) -> dict[str, float]:
        p = dict(fix)
        p.update(zip(free, x))
        return p

    def inputs_of(p: dict[str, float]) -> list:
        if LAG not in p:
            return inputs
        lagged, v = _with_lag(series, vehicle, lag_idx, p[LAG])
        return [dof_input(s, dof, v) for s in lagged]

    def residual(x: np.ndarray) -> np.ndarray:
        p = params(x)
        return np.concatenate(_simulate(p, inputs_of(p), series, v0s)) - y

    x0 = np.array([min(max(start[n], lower[n] + 1e-9), upper[n] - 1e-9) for n in free])
    floor = {"net_buoyancy_n": 1.0, LAG: 0.01}
    scale = np.array([max(abs(v), floor.get(n, 1e-2 * rigid)) for n, v in zip(free, x0)])
    res = least_squares(residual, x0, bounds=([lower[n] for n in free], [upper[n] for n in free]),
                        x_scale=scale, method="trf", xtol=1e-10, ftol=1e-10, gtol=1e-10, max_nfev=400)
    jac = res.jac
    n, k = len(y), len(free)
    dof_free = max(n - k, 1)
    s2 = float(res.fun @ res.fun) / dof_free
    jtj = jac.T @ jac
    cov = s2 * np.linalg.pinv(jtj)
    std = np.sqrt(np.clip(np.diag(cov), 0.0, None))
    with np.errstate(invalid="ignore", divide="ignore"):
        corr = cov / np.outer(std, std)
    corr = np.nan_to_num(corr)
    scaled = jac * np.maximum(np.abs(res.x), scale)  # relative sensitivities (a value near 0: its start's scale)
    sv = np.linalg.svd(scaled, compute_uv=False)
    cond = float(sv[0] / sv[-1]) if sv[-1] > 0 else math.inf
    pairs = [(free[a], free[b], float(corr[a, b])) for a in range(k) for b in range(a + 1, k)
             if abs(corr[a, b]) > CORRELATION_LIMIT]
    damping_pair = any({a, b} == {"linear", "quadratic"} for a, b, _ in pairs)
    if damping_pair and separate_damping and "quadratic" not in fix:
        held = fit_dof(series, dof, vehicle, fix={**fix, "quadratic": vehicle.quadratic_damping[i]},
                       separate_damping=False)
        held.not_separated = pairs + [p for p in held.not_separated if p not in pairs]
        full = {nm: (v, Z95 * sd) for nm, v, sd in zip(free, res.x, std)}
        q = held.estimates["quadratic"]
        q.note = (f"not separated from the linear damping by these logs (correlation "
                  f"{[c for a, b, c in pairs if {a, b} == {'linear', 'quadratic'}][0]:+.3f}; a fit of both gave "
                  f"{full['quadratic'][0]:.4g} +- {full['quadratic'][1]:.2g} and linear {full['linear'][0]:.4g} "
                  f"+- {full['linear'][1]:.2g}): held at the starting vehicle's value; fly steps of several sizes")
        held.estimates["linear"].note = ("fitted with the quadratic damping held at the starting vehicle's value: "
                                         "as good as that value, so not identified")
        held.estimates["linear"].conditional = True
        return held
    est = {}
    for j, nm in enumerate(free):
        est[nm] = Estimate(nm, float(res.x[j]), float(Z95 * std[j]), float(start[nm]), units[nm])
    for nm, v in fix.items():
        est[nm] = Estimate(nm, float(v), math.nan, float(start[nm]), units[nm], fixed=True,
                           note="held at the starting vehicle's value")
    est = {nm: est[nm] for nm in names}
    pred = _simulate(params(res.x), inputs_of(params(res.x)), series, v0s)
    resid = [p - m for p, m in zip(pred, meas)]
    return DofFit(dof=dof, estimates=est, correlation=corr, fitted=free, singular_values=sv, condition=cond,
                  not_separated=pairs, rms_residual=float(math.sqrt(np.mean(res.fun ** 2))), n_samples=n,
                  residuals=resid, predicted=pred, measured=meas, times=[s.t_s for s in series],
                  sources=[s.source for s in series], nfev=int(res.nfev),
                  velocity_sources=[s.velocity_source.get(dof, "") for s in series])


def prediction_error(series: list[LogSeries], dof: str, p: dict[str, float],
                     vehicle: VehicleModel) -> tuple[float, list[np.ndarray]]:
    """RMS error of the model with parameters p simulated against logs it was not fitted to."""
    i = DOF_INDEX[dof]
    v0s = [first_velocity(s, i) for s in series]
    idx = lag_thrusters(series, dof, vehicle) if LAG in p else []
    run, v = _with_lag(series, vehicle, idx, p[LAG]) if idx else (series, vehicle)
    pred = _simulate(p, [dof_input(s, dof, v) for s in run], series, v0s)
    err = np.concatenate([pr - s.nu[:, i] for pr, s in zip(pred, series)])
    return float(math.sqrt(np.mean(err ** 2))), pred
