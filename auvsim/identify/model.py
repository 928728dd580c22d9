"""The decoupled 1-DOF model the identification fits, and the vehicle's coefficients as the plant
derives them (pure: numbers in, numbers out).

Per DOF i (docs/physics.md, *Equation of motion*, with the Munk terms off and the DOFs decoupled):

    M_i v_i' = tau_i + c_i - d1_i v_i - d2_i v_i |v_i| - B_net [heave]

M_i = m + m_a,i (rigid plus added mass or inertia), tau_i the thrusters' generalized force, c_i the
rigid-body Coriolis load of the measured motion (-m (omega x v)_i; yaw: -(I_y - I_x) p q), d2_i
the effective quadratic damping (the vehicle file's quadratic times its tuner) and B_net = B - W
(positive floats: z is down, so it enters the heave equation with a minus sign).
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Optional

import numpy as np

DOF_NAMES = ("surge", "sway", "heave", "roll", "pitch", "yaw")
FITTED_DOFS = ("surge", "sway", "heave", "yaw")  # the DOFs a thruster log can excite on its own
DOF_INDEX = {name: i for i, name in enumerate(DOF_NAMES)}
DOF_UNITS = {  # (velocity, inertia, linear damping, quadratic damping, generalized force)
    "surge": ("m/s", "kg", "kg/s", "kg/m", "N"), "sway": ("m/s", "kg", "kg/s", "kg/m", "N"),
    "heave": ("m/s", "kg", "kg/s", "kg/m", "N"), "yaw": ("rad/s", "kg m^2", "kg m^2/s", "kg m^2", "N m")}


@dataclass(frozen=True)
class ThrusterModel:
    """One thruster as the plant models it (docs/physics.md, *Thrusters*)."""
    name: str
    model: str                      # the thruster_models entry it uses ("" if none)
    position_body_m: tuple[float, float, float]
    direction_body: tuple[float, float, float]
    curve: str                      # linear | quadratic | table
    forward_max_n: float
    backward_max_n: float
    table_points: tuple[tuple[float, float], ...]
    dead_band: float
    max_thrust_n: float
    lag_type: str                   # none | first_order | second_order
    time_constant_s: float
    omega_n_rad_s: float
    zeta: float

    def static_thrust_n(self, command: np.ndarray) -> np.ndarray:
        """Thrust the command gives once the lag has settled: dead band, curve, saturation [N]."""
        c = np.clip(np.asarray(command, dtype=float), -1.0, 1.0)
        if self.dead_band > 0.0:
            mag = np.where(np.abs(c) <= self.dead_band, 0.0, (np.abs(c) - self.dead_band) / (1.0 - self.dead_band))
            c = np.sign(c) * mag
        if self.curve == "table":
            cs, ts = zip(*self.table_points)
            t = np.interp(c, cs, ts)
        else:
            slope = np.where(c >= 0.0, self.forward_max_n, self.backward_max_n)
            t = slope * (c * np.abs(c) if self.curve == "quadratic" else c)
        if self.max_thrust_n > 0.0:
            t = np.clip(t, -self.max_thrust_n, self.max_thrust_n)
        return t

    def generalized(self) -> np.ndarray:
        """Force and moment per newton of thrust, body FRD (6: X, Y, Z, K, M, N)."""
        d = np.array(self.direction_body)
        return np.concatenate([d, np.cross(np.array(self.position_body_m), d)])


@dataclass(frozen=True)
class VehicleModel:
    """The coefficients the plant uses for a vehicle (docs/physics.md), per DOF in DOF_NAMES order."""
    name: str
    mass_kg: float
    inertia_kgm2: tuple[float, float, float]
    added_mass: tuple[float, ...]           # magnitudes, kg or kg m^2
    linear_damping: tuple[float, ...]       # kg/s or kg m^2/s
    quadratic_damping: tuple[float, ...]    # effective (quadratic x tuner), kg/m or kg m^2
    tuner: tuple[float, ...]                # the file's tuners (an overlay keeps them)
    net_buoyancy_n: float
    thrusters: tuple[ThrusterModel, ...] = field(default_factory=tuple)

    def rigid_inertia(self, dof: str) -> float:
        """m for the translations, I_x, I_y, I_z for the rotations."""
        i = DOF_INDEX[dof]
        return self.mass_kg if i < 3 else self.inertia_kgm2[i - 3]

    def total_inertia(self, dof: str) -> float:
        return self.rigid_inertia(dof) + self.added_mass[DOF_INDEX[dof]]

    def true_parameters(self, dof: str) -> dict[str, float]:
        """The model's parameters for one DOF, named as the fit names them."""
        i = DOF_INDEX[dof]
        out = {"inertia": self.total_inertia(dof), "linear": self.linear_damping[i],
               "quadratic": self.quadratic_damping[i]}
        if dof == "heave":
            out["net_buoyancy_n"] = self.net_buoyancy_n
        return out


def added_mass_ellipse(length_m: float, diameter_m: float, mass_kg: float) -> tuple[float, ...]:
    """Added-mass magnitudes of a prolate spheroid a = L/2, b = c = D/2 (Fossen's formulas, as the
    plant's `addedMassEllipse`; docs/physics.md, *Added mass*), scaled by the vehicle mass."""
    a, b = length_m / 2.0, diameter_m / 2.0
    e = math.sqrt(1.0 - (b / a) ** 2)
    log_term = math.log((1.0 + e) / (1.0 - e))
    alpha0 = 2.0 * (1.0 - e * e) / e ** 3 * (log_term / 2.0 - e)
    beta0 = 1.0 / e ** 2 - (1.0 - e * e) / (2.0 * e ** 3) * log_term
    x_u = alpha0 / (2.0 - alpha0) * mass_kg
    y_v = beta0 / (2.0 - beta0) * mass_kg
    d2 = b * b - a * a
    n_r = d2 ** 2 * (alpha0 - beta0) / (5.0 * (2.0 * d2 + (b * b + a * a) * (beta0 - alpha0))) * mass_kg
    return (x_u, y_v, y_v, 0.0, n_r, n_r)


def added_mass_strip(length_m: float, diameter_m: float, mass_kg: float, rho_kg_m3: float) -> tuple[float, ...]:
    """Strip-theory added mass, r = D/2 (docs/physics.md, *Added mass*)."""
    r = diameter_m / 2.0
    y_v = math.pi * rho_kg_m3 * r * r * length_m
    n_r = math.pi * rho_kg_m3 * r * r * length_m ** 3 / 12.0
    return (0.1 * mass_kg, y_v, y_v, 0.0, n_r, n_r)


def quadratic_from_drag_coefficient(dof: str, c_d: float, length_m: float, diameter_m: float,
                                    rho_kg_m3: float) -> float:
    """The quadratic damping the plant computes from C_D (docs/physics.md, *Damping*)."""
    r = diameter_m / 2.0
    if dof == "surge":
        return 0.5 * rho_kg_m3 * math.pi * r * r * c_d
    if dof in ("sway", "heave"):
        return 0.5 * rho_kg_m3 * length_m * diameter_m * c_d
    if dof in ("pitch", "yaw"):
        return rho_kg_m3 * c_d * diameter_m * length_m ** 4 / 128.0
    return 0.0


def vehicle_model(vehicle, thrusters, rho_kg_m3: float = 1000.0) -> VehicleModel:
    """A validated `auvsim.schema.Vehicle` and its resolved thrusters -> the plant's coefficients."""
    L, D, m = vehicle.hull.length_m, vehicle.hull.diameter_m, vehicle.mass_kg
    am = vehicle.added_mass
    if am.method == "table":
        added = tuple(getattr(am.table, d) for d in DOF_NAMES)
    elif am.method == "ellipse":
        added = added_mass_ellipse(L, D, m)
    else:
        added = added_mass_strip(L, D, m, rho_kg_m3)
    linear, quad, tuner = [], [], []
    for d in DOF_NAMES:
        dd = getattr(vehicle.damping, d)
        q = dd.quadratic if dd.quadratic is not None else (
            quadratic_from_drag_coefficient(d, dd.drag_coefficient, L, D, rho_kg_m3)
            if dd.drag_coefficient is not None else 0.0)
        linear.append(dd.linear)
        quad.append(q * dd.tuner)
        tuner.append(dd.tuner)
    models = {}
    for name, site in vehicle.thrusters.items():
        models[name] = site.model or ""
    out = []
    for t in thrusters:
        lag = t.lag
        out.append(ThrusterModel(
            name=t.name, model=models.get(t.name, ""), position_body_m=tuple(t.position_body_m),
            direction_body=tuple(t.direction_body), curve=t.curve, forward_max_n=t.forward_max_n or 0.0,
            backward_max_n=t.backward_max_n or 0.0,
            table_points=tuple(tuple(p) for p in (t.table_points or ())), dead_band=t.dead_band,
            max_thrust_n=t.max_thrust_n, lag_type=lag.type, time_constant_s=lag.time_constant_s or 0.0,
            omega_n_rad_s=lag.omega_n_rad_s or 0.0, zeta=lag.zeta or 0.0))
    return VehicleModel(name=vehicle.name, mass_kg=m,
                        inertia_kgm2=(vehicle.inertia_kgm2.roll, vehicle.inertia_kgm2.pitch, vehicle.inertia_kgm2.yaw),
                        added_mass=tuple(float(a) for a in added), linear_damping=tuple(linear),
                        quadratic_damping=tuple(quad), tuner=tuple(tuner), net_buoyancy_n=vehicle.net_buoyancy_n,
                        thrusters=tuple(out))


# ----------------------------------------------------------------------------- the 1-DOF model

def simulate_velocity(t_s: np.ndarray, force: np.ndarray, v0: float, inertia: float, linear: float,
                      quadratic: float, bias: float = 0.0, force_start: Optional[np.ndarray] = None,
                      force_mid: Optional[np.ndarray] = None) -> np.ndarray:
    """v(t) of M v' = f(t) + bias - d1 v - d2 v|v| from v(t_0) = v0, by classical RK4 over each
    sample interval (at the 0.1 s control period of the shipped scenarios and time constants of
    seconds its error is below 1e-6 of the velocity). `force` holds f at the samples; over interval
    k (t_k, t_k+1] the force starts at force_start[k] (its value just after t_k) and passes
    force_mid[k] at the middle; without them f is linear between the samples."""
    n = len(t_s)
    v = np.empty(n)
    v[0] = v0
    inv_m = 1.0 / inertia
    x = float(v0)
    tl, fl = t_s.tolist(), (force + bias).tolist()
    fs = fl[:-1] if force_start is None else (force_start + bias).tolist()
    fmid = [0.5 * (a + b) for a, b in zip(fl[:-1], fl[1:])] if force_mid is None else (force_mid + bias).tolist()
    for k in range(n - 1):
        h = tl[k + 1] - tl[k]
        f0, fm, f1 = fs[k], fmid[k], fl[k + 1]
        k1 = (f0 - linear * x - quadratic * x * abs(x)) * inv_m
        y = x + 0.5 * h * k1
        k2 = (fm - linear * y - quadratic * y * abs(y)) * inv_m
        y = x + 0.5 * h * k2
        k3 = (fm - linear * y - quadratic * y * abs(y)) * inv_m
        y = x + h * k3
        k4 = (f1 - linear * y - quadratic * y * abs(y)) * inv_m
        x = x + h / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
        v[k + 1] = x
    return v


def equation_error(velocity: np.ndarray, acceleration: np.ndarray, force: np.ndarray,
                   with_bias: bool) -> tuple[np.ndarray, np.ndarray]:
    """Linear least squares on the equation of motion, f = M a + d1 v + d2 v|v| [+ B_net]:
    the estimates [M, d1, d2(, B_net)] and their singular values (scipy.linalg.lstsq)."""
    from scipy.linalg import lstsq
    cols = [acceleration, velocity, velocity * np.abs(velocity)]
    if with_bias:
        cols.append(np.ones_like(velocity))
    a = np.column_stack(cols)
    x, _, _, sv = lstsq(a, force)
    return x, sv
