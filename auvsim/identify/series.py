"""Decoded bus messages -> the time series the fit uses (pure: messages and numbers in, arrays out).

Velocities: the body velocities AUV_NAV measures (DVL, gyro) when its valid bits say so;
otherwise the derivative of the measured position (rotated into the body frame by the measured
heading) and heading, by a Savitzky-Golay filter (scipy.signal.savgol_filter). Each signal's
transport delay, when known, is taken off its time stamps, so the series are on the truth's time.
Thrust: AUV_THRUSTER_STATE's measured thrust when the log has it; otherwise the commands through
the vehicle's static curve and lag.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from auvbus.contract import VALID_ANGULAR_VELOCITY, VALID_ATTITUDE, VALID_DEPTH, VALID_POSITION, VALID_VELOCITY
from auvsim.identify.model import DOF_NAMES, ThrusterModel, VehicleModel

SAVGOL_WINDOW_S = 1.5   # derivative window: spans 15 samples at 10 Hz, long enough to average the 0.1 m quantizer
SAVGOL_ORDER = 2
MIN_VALID_SHARE = 0.9       # a signal is used when at least this share of the AUV_NAV messages hold it


@dataclass(frozen=True)
class NavDelays:
    """The transport delays of the navigation's signals [s] (0: none or unknown)."""
    position_s: float = 0.0
    depth_s: float = 0.0
    heading_s: float = 0.0
    velocity_s: float = 0.0
    angular_velocity_s: float = 0.0


@dataclass
class LogSeries:
    """One log on one time base (the thrust's samples, truth time) [s, SI]."""
    source: str
    t_s: np.ndarray                      # (n,)
    nu: np.ndarray                       # (n, 6) body velocity u v w p q r [m/s, rad/s]
    velocity_source: dict[str, str]      # per DOF: "measured" (DVL/gyro) or "differentiated"
    thrust_n: np.ndarray                 # (n, k) per thruster [N]
    command: np.ndarray                  # (n, k) applied commands [-1, 1]
    thruster_names: tuple[str, ...]
    thrust_measured: bool                # thrust from AUV_THRUSTER_STATE (else: commands through the model)
    tau: np.ndarray = field(default=None)        # (n, 6) generalized thruster force [N, N m]
    coupling: np.ndarray = field(default=None)   # (n, 6) rigid-body Coriolis load of the measured motion

    def duration_s(self) -> float:
        return float(self.t_s[-1] - self.t_s[0]) if len(self.t_s) else 0.0


def _unwrap(angles: np.ndarray) -> np.ndarray:
    return np.unwrap(angles)


def _derivative(t_s: np.ndarray, x: np.ndarray) -> np.ndarray:
    from scipy.signal import savgol_filter
    dt = float(np.median(np.diff(t_s)))
    window = max(SAVGOL_ORDER + 2, int(round(SAVGOL_WINDOW_S / dt)) | 1)
    if window > len(x):
        window = len(x) if len(x) % 2 else len(x) - 1
    return savgol_filter(x, window, SAVGOL_ORDER, deriv=1, delta=dt)


def nav_velocities(nav: list, delays: NavDelays, differentiate: bool = False
                   ) -> tuple[dict[str, tuple[np.ndarray, np.ndarray]], dict[str, str]]:
    """Per DOF (u, v, w, p, q, r), (time on the truth's clock [s], body velocity) from AUV_NAV messages.
    `differentiate`: from the positions and the heading even where a DVL and a gyro are valid."""
    if len(nav) < 5:
        raise ValueError(f"the log has {len(nav)} AUV_NAV messages: at least 5 are needed")
    t = np.array([m.utime for m in nav], dtype=float) * 1e-6
    valid = np.array([m.valid for m in nav])
    out: dict[str, tuple[np.ndarray, np.ndarray]] = {}
    source: dict[str, str] = {}
    vel = np.array([m.velocity_body for m in nav], dtype=float)
    ang = np.array([m.angular_velocity_body for m in nav], dtype=float)
    pos = np.array([m.position_ned for m in nav], dtype=float)
    rpy = np.array([m.rpy for m in nav], dtype=float)

    def rows(bit: int) -> np.ndarray | None:
        """The messages with the bit set, if most have it (a sensor's first readings wait for its delay)."""
        mask = (valid & bit) != 0
        return mask if mask.sum() >= max(5, int(MIN_VALID_SHARE * len(nav))) else None
    vel_rows = None if differentiate else rows(VALID_VELOCITY)
    ang_rows = None if differentiate else rows(VALID_ANGULAR_VELOCITY)
    pos_rows, depth_rows, att_rows = rows(VALID_POSITION), rows(VALID_DEPTH), rows(VALID_ATTITUDE)
    if vel_rows is not None:
        for i, d in enumerate(("surge", "sway", "heave")):
            out[d] = (t[vel_rows] - delays.velocity_s, vel[vel_rows, i])
            source[d] = "measured"
    else:
        if pos_rows is not None and att_rows is not None:
            th = t[pos_rows] - delays.position_s
            heading = np.interp(th, t[att_rows] - delays.heading_s, _unwrap(rpy[att_rows, 2]))
            vn, ve = _derivative(th, pos[pos_rows, 0]), _derivative(th, pos[pos_rows, 1])
            c, s = np.cos(heading), np.sin(heading)
            out["surge"] = (th, c * vn + s * ve)
            out["sway"] = (th, -s * vn + c * ve)
            source["surge"] = source["sway"] = "differentiated"
        if depth_rows is not None:
            td = t[depth_rows] - delays.depth_s
            out["heave"] = (td, _derivative(td, pos[depth_rows, 2]))
            source["heave"] = "differentiated"
    if ang_rows is not None:
        for i, d in enumerate(("roll", "pitch", "yaw")):
            out[d] = (t[ang_rows] - delays.angular_velocity_s, ang[ang_rows, i])
            source[d] = "measured"
    elif att_rows is not None:
        th = t[att_rows] - delays.heading_s
        out["yaw"] = (th, _derivative(th, _unwrap(rpy[att_rows, 2])))
        source["yaw"] = "differentiated"
    if not out:
        raise ValueError("AUV_NAV's valid bits leave no velocity, position, depth or heading to identify from")
    return out, source


def lagged_thrust(thruster: ThrusterModel, t_s: np.ndarray, command: np.ndarray) -> np.ndarray:
    """The thrust the plant delivers for a command series held over each interval (the command at
    sample k is the one applied during (t_{k-1}, t_k], as AUV_THRUSTER_STATE reports it), through
    the thruster's static curve and lag, discretised exactly for a held input."""
    static = thruster.static_thrust_n(command)
    n = len(t_s)
    out = np.zeros(n)
    if thruster.lag_type == "none":
        return static
    dts = np.diff(t_s, prepend=t_s[0])
    if thruster.lag_type == "first_order":
        x = 0.0
        for k in range(n):
            a = np.exp(-dts[k] / thruster.time_constant_s)
            x = a * x + (1.0 - a) * static[k]
            out[k] = x
        return out
    from scipy.linalg import expm
    w, z = thruster.omega_n_rad_s, thruster.zeta
    a_c = np.array([[0.0, 1.0], [-w * w, -2.0 * z * w]])
    b_c = np.array([0.0, w * w])
    x = np.zeros(2)
    cache: dict[float, tuple[np.ndarray, np.ndarray]] = {}
    for k in range(n):
        h = round(float(dts[k]), 9)
        if h not in cache:
            big = np.zeros((3, 3))
            big[:2, :2], big[:2, 2] = a_c * h, b_c * h
            e = expm(big)
            cache[h] = (e[:2, :2], e[:2, 2])
        ad, bd = cache[h]
        x = ad @ x + bd * static[k]
        out[k] = x[0]
    return out


def log_series(source: str, nav: list, thruster_states: list, thruster_commands: list, vehicle: VehicleModel,
               delays: NavDelays, use_measured_thrust: bool = True, differentiate: bool = False) -> LogSeries:
    """One log's decoded messages -> its series on the thrust's time base (AUV_THRUSTER_STATE's, or
    AUV_THRUSTER_CMD's when the log has no thruster state)."""
    velocities, vsource = nav_velocities(nav, delays, differentiate)
    names = tuple(t.name for t in vehicle.thrusters)
    if thruster_states:
        t_thr = np.array([m.utime for m in thruster_states], dtype=float) * 1e-6
        index = {n: i for i, n in enumerate(thruster_states[0].names)}
        missing = [n for n in names if n not in index]
        if missing:
            raise ValueError(f"AUV_THRUSTER_STATE names no thruster {', '.join(missing)} of the vehicle "
                             f"{vehicle.name}: the log is of another vehicle (its thrusters: "
                             f"{', '.join(thruster_states[0].names)})")
        cmd = np.array([[m.command_applied[index[n]] for n in names] for m in thruster_states], dtype=float)
        thrust = np.array([[m.thrust[index[n]] for n in names] for m in thruster_states], dtype=float)
        measured = use_measured_thrust
    elif thruster_commands:
        # A command answers its tick and is applied until the next: it is the state's command_applied
        # one sample later.
        t_cmd = np.array([m.utime for m in thruster_commands], dtype=float) * 1e-6
        last: dict[str, float] = {n: 0.0 for n in names}
        rows = []
        for m in thruster_commands:
            for n, c in zip(m.names, m.command):
                if n in last:
                    last[n] = float(c)
            rows.append([last[n] for n in names])
        cmd_at = np.array(rows)
        dt = float(np.median(np.diff(t_cmd))) if len(t_cmd) > 1 else 0.1
        t_thr = np.concatenate([t_cmd, [t_cmd[-1] + dt]])
        cmd = np.vstack([np.zeros((1, len(names))), cmd_at])
        thrust = np.zeros_like(cmd)
        measured = False
    else:
        raise ValueError("the log has neither AUV_THRUSTER_STATE nor AUV_THRUSTER_CMD: no input to identify from")
    if not measured:
        thrust = np.column_stack([lagged_thrust(tm, t_thr, cmd[:, i]) for i, tm in enumerate(vehicle.thrusters)])
    # One time base: the thrust's samples inside every velocity series' span.
    lo = max(float(ts[0]) for ts, _ in velocities.values())
    hi = min(float(ts[-1]) for ts, _ in velocities.values())
    keep = (t_thr >= lo - 1e-9) & (t_thr <= hi + 1e-9)
    t = t_thr[keep]
    if len(t) < 5:
        raise ValueError("the navigation and the thrust overlap in fewer than 5 samples")
    nu = np.zeros((len(t), 6))
    for i, d in enumerate(DOF_NAMES):
        if d in velocities:
            ts, vs = velocities[d]
            nu[:, i] = np.interp(t, ts, vs)
    s = LogSeries(source=source, t_s=t, nu=nu, velocity_source=vsource, thrust_n=thrust[keep], command=cmd[keep],
                  thruster_names=names, thrust_measured=measured)
    s.tau = s.thrust_n @ np.array([tm.generalized() for tm in vehicle.thrusters])
    s.coupling = coriolis_load(nu, vehicle)
    return s


def coriolis_load(nu: np.ndarray, vehicle: VehicleModel) -> np.ndarray:
    """-m (omega x v) on the translations and -(omega x I omega) on the rotations, from the
    measured motion: the rigid-body terms MuJoCo integrates (docs/physics.md, *The thesis model as a
    special case*), known once m and I are."""
    m = vehicle.mass_kg
    ix, iy, iz = vehicle.inertia_kgm2
    u, v, w, p, q, r = (nu[:, i] for i in range(6))
    out = np.zeros_like(nu)
    out[:, 0] = -m * (q * w - r * v)
    out[:, 1] = -m * (r * u - p * w)
    out[:, 2] = -m * (p * v - q * u)
    out[:, 3] = -(iz - iy) * q * r
    out[:, 4] = -(ix - iz) * r * p
    out[:, 5] = -(iy - ix) * p * q
    return out


def excitation(series: list[LogSeries], vehicle: VehicleModel) -> dict[str, float]:
    """Per DOF, the RMS of its thruster force over the logs as a fraction of the most the thrusters
    can give it (sum over thrusters of max thrust x |force or moment per newton|)."""
    gen = np.array([tm.generalized() for tm in vehicle.thrusters])
    cap = np.array([max(tm.forward_max_n, tm.backward_max_n, max((abs(p[1]) for p in tm.table_points),
                                                               default=0.0)) for tm in vehicle.thrusters])
    scale = np.abs(gen).T @ cap
    tau = np.vstack([s.tau for s in series])
    out = {}
    for i, d in enumerate(DOF_NAMES):
        out[d] = float(np.sqrt(np.mean(tau[:, i] ** 2)) / scale[i]) if scale[i] > 0 else 0.0
    return out


def dof_acceleration(s: LogSeries, dof_index: int) -> np.ndarray:
    """The DOF's acceleration, the Savitzky-Golay derivative of its velocity series."""
    return _derivative(s.t_s, s.nu[:, dof_index])


def first_velocity(s: LogSeries, dof_index: int) -> float:
    """The DOF's velocity at the series' first sample, where its simulation starts."""
    return float(s.nu[0, dof_index])


def interval_thrust(s: LogSeries, vehicle: VehicleModel) -> tuple[np.ndarray, np.ndarray]:
    """The generalized thruster force just after each sample and at the middle of each interval
    ((n - 1, 6) each), from the samples and each thruster's lag. AUV_THRUSTER_STATE's thrust at t_k is
    the thrust at that instant, the command it reports the one held over (t_k-1, t_k]. Without lag
    the thrust jumps to the new sample's value at the interval's start; a first-order lag of T
    relaxes from the old sample towards the static thrust T_s (recovered from the two samples,
    T_k = T_s + (T_k-1 - T_s) exp(-h / T), so the static curve need not be known); a second-order
    lag is smooth at 0.1 s and taken linear between the samples."""
    thrust = s.thrust_n
    h = np.diff(s.t_s)
    start = np.empty((len(h), thrust.shape[1]))
    mid = np.empty_like(start)
    for i, tm in enumerate(vehicle.thrusters):
        t0, t1 = thrust[:-1, i], thrust[1:, i]
        if tm.lag_type == "none":
            start[:, i] = mid[:, i] = t1
        elif tm.lag_type == "first_order":
            a = np.exp(-h / tm.time_constant_s)
            static = (t1 - a * t0) / (1.0 - a)
            start[:, i] = t0
            mid[:, i] = static + (t0 - static) * np.exp(-0.5 * h / tm.time_constant_s)
        else:
            start[:, i] = t0
            mid[:, i] = 0.5 * (t0 + t1)
    gen = np.array([tm.generalized() for tm in vehicle.thrusters])
    return start @ gen, mid @ gen
