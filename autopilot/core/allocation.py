"""Thrust allocation: demanded body wrench -> thrusts -> normalized commands.

Thrust configuration matrix B (6 x n, rows X Y Z K M N, body FRD, about the CG): column i is
[d_i; r_i x d_i]. The allocation is prioritized: the controlled DOFs (surge X, sway Y, heave Z,
yaw N) are solved first, B_c T = tau; roll K and pitch M, wherever some thruster excites them,
are then brought as close to zero as the controlled solution leaves room for (within the null
space of B_c), and among those thrusts the weighted minimum norm is taken. So a vertical pair
gives heave without pitch while it can, and a lateral pair below the CG still gives the full sway
force and leaves its roll moment to the restoring moment (a least-squares compromise would fall
short in sway, and the integrator's anti-windup would read that as saturation). The same order
holds at the limits: an uneven vertical pair whose near thruster saturates delivers more heave
with some pitch rather than less heave without.
When that violates a thrust limit, saturated thrusters are fixed at their limits and the rest
re-solved (redistribution, only useful where B_c has a null space); if the demand still cannot
be met, the largest fraction s of it that can is delivered, so the achieved wrench stays
parallel to the demand. Thrust -> command through the inverse static thrust curve (docs/physics.md, Thrusters).

CommandMixer is the other output law (`autopilot.output: command`, the thesis's own, sec. 3.4.2):
each DOF's PID output is already a normalized command (servo degrees / 90), sent to the
thrusters acting in that DOF without inverting their thrust curve. A thruster's share of a DOF
is its entry in the allocator's column for that DOF (the thrusts per unit of that DOF's demand,
roll and pitch kept near zero as above) divided by the column's largest entry, so the thruster
that works hardest in the DOF gets the command itself: +1 for both thrusters of a sway or heave
pair, +1 and -1 for a differential yaw pair, +1 for the stern propeller in surge. Commands of
several DOFs add up; when a sum exceeds 1 in magnitude, every command is scaled by the same
factor (the largest that keeps them all within [-1, 1]), so the commands keep the proportions
the DOFs asked for and each DOF is told the fraction it got (for the integrators' anti-windup).
"""

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Final, Literal, Protocol

import numpy as np

# A wrench is [X Y Z K M N]: force [N] along body x y z, moment [N m] about body x y z.
CONTROLLED_AXES: Final = (0, 1, 2, 5)  # surge, sway, heave, yaw as rows of the wrench
_PASSIVE_AXES: Final = (3, 4)  # roll, pitch: kept near zero, second to the controlled axes


@dataclass(frozen=True)
class Thruster:
    """One thruster, thruster-model fields resolved. Body FRD frame, origin at the CG."""

    name: str
    position_body_m: tuple[float, ...]  # x, y, z (checked)
    direction_body: tuple[float, ...]  # unit vector of positive thrust
    curve: Literal["linear", "quadratic", "table"]
    forward_max_n: float  # thrust at command +1 (linear, quadratic)
    backward_max_n: float  # thrust magnitude at command -1 (linear, quadratic)
    table_points: tuple[tuple[float, float], ...] = ()  # (c_eff, thrust [N]), table curve only
    dead_band: float = 0.0  # |c| below it gives no thrust [-]
    max_thrust_n: float = 0.0  # saturation of |thrust|; 0 = none
    # (most negative, most positive) deliverable thrust [N], set once checked
    thrust_limits_n: tuple[float, float] = field(init=False, repr=False, compare=False, default=(0.0, 0.0))

    def __post_init__(self) -> None:
        if len(self.position_body_m) != 3 or len(self.direction_body) != 3:
            raise ValueError(f"{self.name}: position and direction need 3 components")
        if abs(math.hypot(*self.direction_body) - 1.0) > 1e-6:
            raise ValueError(f"{self.name}: direction_body must be a unit vector")
        if self.curve not in ("linear", "quadratic", "table"):
            raise ValueError(f"{self.name}: unknown curve {self.curve!r}")
        if not (self.forward_max_n > 0.0 and self.backward_max_n > 0.0):
            raise ValueError(f"{self.name}: forward_max_n and backward_max_n must be > 0")
        if not 0.0 <= self.dead_band < 1.0:
            raise ValueError(f"{self.name}: dead_band must be in [0, 1)")
        if self.max_thrust_n < 0.0:
            raise ValueError(f"{self.name}: max_thrust_n must be >= 0")
        if self.curve == "table":
            c, t = self._table
            if len(c) < 2 or np.any(np.diff(c) <= 0.0) or np.any(np.diff(t) <= 0.0):
                raise ValueError(f"{self.name}: table_points must be strictly increasing")
            if not (c[0] <= 0.0 <= c[-1]) or abs(np.interp(0.0, c, t)) > 1e-12:
                raise ValueError(f"{self.name}: table_points must pass through (0, 0)")
        object.__setattr__(self, "thrust_limits_n", (self.thrust_n(-1.0), self.thrust_n(1.0)))

    @classmethod
    def from_dict(cls, spec: Mapping) -> "Thruster":
        """From the resolved vehicle-file dict (model fields merged in); unknown keys ignored,
        None means absent. A table curve's forward/backward maxima are its end points."""
        spec = {k: v for k, v in spec.items() if v is not None}
        table = tuple((float(c), float(t)) for c, t in spec.get("table_points", ()))
        return cls(
            name=str(spec["name"]),
            position_body_m=tuple(float(x) for x in spec["position_body_m"]),
            direction_body=tuple(float(x) for x in spec["direction_body"]),
            curve=spec["curve"],
            forward_max_n=float(spec["forward_max_n"] if "forward_max_n" in spec else table[-1][1]),
            backward_max_n=float(spec["backward_max_n"] if "backward_max_n" in spec else -table[0][1]),
            table_points=table,
            dead_band=float(spec.get("dead_band", 0.0)),
            max_thrust_n=float(spec.get("max_thrust_n", 0.0)),
        )

    @property
    def _table(self) -> tuple[np.ndarray, np.ndarray]:
        points = np.asarray(self.table_points, dtype=float).reshape(-1, 2)
        return points[:, 0], points[:, 1]

    def _curve_thrust_n(self, c_eff: float) -> float:
        if self.curve == "table":
            c, t = self._table
            return float(np.interp(c_eff, c, t))
        slope_n = self.forward_max_n if c_eff >= 0.0 else self.backward_max_n
        return slope_n * (c_eff if self.curve == "linear" else c_eff * abs(c_eff))

    def _curve_command(self, thrust_n: float) -> float:
        if self.curve == "table":
            c, t = self._table
            return float(np.interp(thrust_n, t, c))
        ratio = thrust_n / (self.forward_max_n if thrust_n >= 0.0 else self.backward_max_n)
        return ratio if self.curve == "linear" else math.copysign(math.sqrt(abs(ratio)), ratio)

    def thrust_n(self, command: float) -> float:
        """Static thrust along the direction for a command in [-1, 1] [N]."""
        command = min(max(command, -1.0), 1.0)
        if abs(command) < self.dead_band or command == 0.0:
            return 0.0
        c_eff = math.copysign((abs(command) - self.dead_band) / (1.0 - self.dead_band), command)
        thrust_n = self._curve_thrust_n(c_eff)
        if self.max_thrust_n > 0.0:
            thrust_n = min(max(thrust_n, -self.max_thrust_n), self.max_thrust_n)
        return thrust_n

    def command(self, thrust_n: float) -> float:
        """Inverse of `thrust_n`: the command in [-1, 1] giving this thrust (clamped to limits)."""
        low_n, high_n = self.thrust_limits_n
        thrust_n = min(max(thrust_n, low_n), high_n)
        if thrust_n == 0.0:
            return 0.0
        c_eff = min(max(self._curve_command(thrust_n), -1.0), 1.0)
        return math.copysign(self.dead_band + abs(c_eff) * (1.0 - self.dead_band), c_eff)


def _dot(row: tuple[float, ...], values: list[float]) -> float:
    """sum(row[k] values[k]): an indexed loop, which mypyc compiles to float arithmetic."""
    total = 0.0
    for k in range(len(row)):
        total += row[k] * values[k]
    return total


class PlacedThruster(Protocol):
    """What the configuration matrix needs of a thruster (a Thruster, or the schema's)."""

    @property
    def position_body_m(self) -> Sequence[float]: ...

    @property
    def direction_body(self) -> Sequence[float]: ...


def configuration_matrix(thrusters: Sequence[PlacedThruster]) -> np.ndarray:
    """B (6 x n): wrench [X Y Z K M N] about the CG per newton of each thruster's thrust."""
    columns = []
    for thruster in thrusters:
        d = np.asarray(thruster.direction_body, dtype=float)
        r = np.asarray(thruster.position_body_m, dtype=float)
        columns.append(np.concatenate([d, np.cross(r, d)]))
    return np.column_stack(columns)


# A value made every control period: a plain class, not a dataclass, so that mypyc compiles its
# __init__ (autopilot/core/__init__.py).
class AllocationResult:
    thrust_n: tuple[float, ...]  # per thruster, in the allocator's order [N]
    commands: dict[str, float]  # per thruster name, normalized [-1, 1]
    demanded_wrench: tuple[float, ...]  # [X Y Z K M N]: the controlled axes' demand, roll and pitch 0 [N, N m]
    achieved_wrench: tuple[float, ...]  # B @ thrust_n [N, N m]
    scale: float  # fraction of the demand delivered: 1 unless saturated [-]
    saturated: tuple[bool, ...]  # per controlled axis: demand not delivered in full

    def __init__(
        self, thrust_n: tuple[float, ...], commands: dict[str, float], demanded_wrench: tuple[float, ...],
        achieved_wrench: tuple[float, ...], scale: float, saturated: tuple[bool, ...]
    ) -> None:
        self.thrust_n = thrust_n
        self.commands = commands
        self.demanded_wrench = demanded_wrench
        self.achieved_wrench = achieved_wrench
        self.scale = scale
        self.saturated = saturated


class Allocator:
    """Weighted pseudo-inverse allocation with redistribution and direction-keeping scaling."""

    def __init__(
        self,
        thrusters: Sequence[Thruster],
        controlled_axes: Sequence[int] = CONTROLLED_AXES,
        weights: Sequence[float] | None = None,
        tolerance: float = 1e-9,
    ) -> None:
        """weights: per-thruster cost of thrust squared (default 1); tolerance: relative
        residual [-] below which a wrench counts as delivered."""
        if not thrusters:
            raise ValueError("no thrusters to allocate to")
        self.thrusters = tuple(thrusters)
        self.controlled_axes = tuple(controlled_axes)
        self.matrix = configuration_matrix(self.thrusters)
        scale_n = np.abs(self.matrix).max()
        excited = [a for a in _PASSIVE_AXES if a not in self.controlled_axes
                   and np.abs(self.matrix[a]).max() > 1e-12 * scale_n]
        self.passive_axes = tuple(excited)  # roll/pitch rows second in priority
        self._b = self.matrix[list(self.controlled_axes)]  # rows solved exactly
        self._b_passive = self.matrix[list(self.passive_axes)]
        w = np.ones(len(self.thrusters)) if weights is None else np.asarray(weights, float)
        if w.shape != (len(self.thrusters),) or np.any(w <= 0.0):
            raise ValueError("weights must be one positive value per thruster")
        self._inverse_weights = 1.0 / w
        limits = np.array([t.thrust_limits_n for t in self.thrusters])
        self._low_n, self._high_n = limits[:, 0], limits[:, 1]
        self.tolerance = tolerance
        self.has_null_space = np.linalg.matrix_rank(self._b) < len(self.thrusters)
        self._all_free = np.ones(len(self.thrusters), bool)
        self._solutions: dict[bytes, tuple[np.ndarray, np.ndarray]] = {}  # free set -> _solution_matrices
        self._solutions[self._all_free.tobytes()] = self._solution_matrices(self._all_free)
        pinv_all = self._solutions[self._all_free.tobytes()][0]  # the common, unsaturated case
        # The same matrices as plain rows: for a handful of thrusters, Python arithmetic is
        # several times faster than numpy's per-call overhead, and `allocate` runs every period.
        self._pinv_rows = tuple(tuple(float(x) for x in row) for row in pinv_all)
        self._matrix_rows = tuple(tuple(float(x) for x in row) for row in self.matrix)
        margin = self.tolerance * np.maximum(np.abs(self._low_n), self._high_n)
        self._bounds = tuple((float(lo), float(hi), float(m)) for lo, hi, m in zip(self._low_n, self._high_n, margin))
        self.redistributions = 0  # redistribution solves the last `allocate` made (each fixes thrusters and re-solves)

    def allocate(self, wrench: Sequence[float]) -> AllocationResult:
        """Thrusts and commands for a demanded wrench [X Y Z K M N] [N, N m]; only the controlled
        axes are honoured, roll and pitch are kept as near zero as they allow."""
        self.redistributions = 0
        fast = self._allocate_unsaturated(wrench)
        if fast is not None:
            return fast
        demanded = np.zeros(6)
        axes = list(self.controlled_axes)
        demanded[axes] = np.asarray(wrench, dtype=float)[axes]
        tau = demanded[axes]

        thrust = self._pseudo_inverse(tau, self._all_free)
        scale = 1.0
        if not self._feasible(thrust):
            scale_pinv = self._largest_scale(thrust)
            thrust, scale = scale_pinv * thrust, scale_pinv
            if self.has_null_space:
                thrust, scale = self._redistribute_scaled(tau, thrust, scale_pinv)
        thrust = np.clip(thrust, self._low_n, self._high_n)
        achieved = self.matrix @ thrust
        size = self.tolerance * (1.0 + np.abs(demanded).max())
        saturated = tuple(bool(abs(achieved[a] - demanded[a]) > size) for a in axes)
        commands = {t.name: t.command(float(f)) for t, f in zip(self.thrusters, thrust)}
        return AllocationResult(tuple(thrust.tolist()), commands, tuple(demanded.tolist()), tuple(achieved.tolist()),
                                float(scale), saturated)

    def _allocate_unsaturated(self, wrench: Sequence[float]) -> AllocationResult | None:
        """`allocate` when the plain pseudo-inverse is within the thrust limits (the usual case),
        in plain Python; None otherwise."""
        axes = self.controlled_axes
        tau = [float(wrench[a]) for a in axes]
        thrust = []
        for row, (low, high, margin) in zip(self._pinv_rows, self._bounds):
            f = _dot(row, tau)
            if f < low - margin or f > high + margin:
                return None
            thrust.append(low if f < low else high if f > high else f)
        achieved = tuple([_dot(row, thrust) for row in self._matrix_rows])
        demanded = [0.0] * 6
        for a, f in zip(axes, tau):
            demanded[a] = f
        size = self.tolerance * (1.0 + max(map(abs, tau), default=0.0))
        saturated = tuple([abs(achieved[a] - demanded[a]) > size for a in axes])
        commands = {t.name: t.command(f) for t, f in zip(self.thrusters, thrust)}
        return AllocationResult(tuple(thrust), commands, tuple(demanded), achieved, 1.0, saturated)

    def _solution_matrices(self, free: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(P, Q) with T_free = P tau + Q p for the free thrusters' columns, tau the controlled
        demand and p the roll/pitch target. In scaled thrusts u = W^(1/2) T: u0 = A^+ tau solves
        the controlled rows (A = B_c W^(-1/2); least squares where they have no solution); the
        correction Z y inside A's null space Z that brings the passive rows C = B_p W^(-1/2)
        nearest p is y = (C Z)^+ (p - C u0), the smallest such (so the minimum norm overall)."""
        w_inv_sqrt = np.sqrt(self._inverse_weights[free])
        a = self._b[:, free] * w_inv_sqrt
        a_pinv = np.linalg.pinv(a)
        n_free, n_passive = a.shape[1], self._b_passive.shape[0]
        projector, passive_gain = np.eye(n_free), np.zeros((n_free, n_passive))
        if n_passive:
            _, singular, vt = np.linalg.svd(a)
            cutoff = max(a.shape) * np.finfo(float).eps * (singular[0] if singular.size else 0.0)
            z = vt[int(np.sum(singular > cutoff)):].T  # orthonormal basis of A's null space
            if z.shape[1]:
                c = self._b_passive[:, free] * w_inv_sqrt
                passive_gain = z @ np.linalg.pinv(c @ z)
                projector = projector - passive_gain @ c
        return w_inv_sqrt[:, None] * (projector @ a_pinv), w_inv_sqrt[:, None] * passive_gain

    def _pseudo_inverse(self, tau: np.ndarray, free: np.ndarray,
                        passive_target: np.ndarray | None = None) -> np.ndarray:
        """Thrusts of the free thrusters solving B_c T = tau on the controlled axes (least
        squares where it has no solution) with roll and pitch nearest `passive_target` (zero by
        default), then the minimum weighted norm; the others zero."""
        key = free.tobytes()  # at most 2^n sets of free thrusters: each solved once
        if key not in self._solutions:
            self._solutions[key] = self._solution_matrices(free)
        p_matrix, q_matrix = self._solutions[key]
        thrust = np.zeros(len(self.thrusters))
        thrust[free] = p_matrix @ tau
        if passive_target is not None and q_matrix.shape[1]:
            thrust[free] += q_matrix @ passive_target
        return thrust

    def _feasible(self, thrust: np.ndarray) -> bool:
        margin = self.tolerance * np.maximum(np.abs(self._low_n), self._high_n)
        return bool(np.all(thrust >= self._low_n - margin)
                    and np.all(thrust <= self._high_n + margin))

    def _largest_scale(self, thrust: np.ndarray) -> float:
        """Largest s in [0, 1] with s * thrust within the limits (0 is always within them)."""
        ratios = [high / f if f > 0.0 else low / f
                  for f, low, high in zip(thrust, self._low_n, self._high_n) if f != 0.0]
        return min([1.0] + ratios)

    def _redistribute(self, tau: np.ndarray) -> np.ndarray | None:
        """Fix thrusters that exceed a limit at it and re-solve the rest; None if tau is then
        still not delivered exactly within the limits."""
        self.redistributions += 1
        n = len(self.thrusters)
        fixed = np.zeros(n, bool)
        thrust = np.zeros(n)
        for _ in range(n):
            residual = tau - self._b[:, fixed] @ thrust[fixed]
            passive = -self._b_passive[:, fixed] @ thrust[fixed]  # cancel what the fixed ones excite
            free_thrust = self._pseudo_inverse(residual, ~fixed, passive)
            thrust[~fixed] = free_thrust[~fixed]
            over = ~fixed & ((thrust > self._high_n) | (thrust < self._low_n))
            if not over.any():
                break
            thrust[over] = np.clip(thrust[over], self._low_n[over], self._high_n[over])
            fixed |= over
        residual_n = float(np.linalg.norm(self._b @ thrust - tau))
        delivered = residual_n <= self.tolerance * (1.0 + np.abs(tau).max())
        return thrust if delivered and self._feasible(thrust) else None

    def _redistribute_scaled(
        self, tau: np.ndarray, scaled_thrust: np.ndarray, scale_pinv: float
    ) -> tuple[np.ndarray, float]:
        """Largest fraction of tau that redistribution delivers, by bisection from the plain
        pseudo-inverse's fraction scale_pinv (whose thrusts are scaled_thrust)."""
        full = self._redistribute(tau)
        if full is not None:
            return full, 1.0
        # The deliverable fractions form an interval from 0: if redistribution cannot go even a
        # little beyond the plain fraction (the limiting thruster is fixed by the controlled demand
        # alone, or a pair saturates together, like a vertical pair at full heave), the bisection
        # would only confirm it, 50 times over.
        if self._redistribute(min(1.0, scale_pinv * (1.0 + 1e-6)) * tau) is None:
            return scaled_thrust, scale_pinv
        low, high, best = scale_pinv, 1.0, scaled_thrust
        for _ in range(50):
            middle = 0.5 * (low + high)
            candidate = self._redistribute(middle * tau)
            if candidate is None:
                high = middle
            else:
                low, best = middle, candidate
        return best, low


class CommandMixer:
    """Command-valued output (see the module docstring): per-DOF normalized commands -> thruster
    commands, without inverting the thrust curves. The result's thrust and achieved wrench are the
    static thrusts (thrust curve, no lag) of the commands sent; its demanded wrench holds each
    controlled DOF's command demand on its axis (normalized, not N or N m)."""

    def __init__(self, allocator: Allocator) -> None:
        self.thrusters = allocator.thrusters
        self.controlled_axes = allocator.controlled_axes
        self._matrix_rows = allocator._matrix_rows
        pinv_rows = allocator._pinv_rows  # thruster x controlled axis: thrust per unit demand
        shares: list[tuple[float, ...]] = []
        for dof in range(len(self.controlled_axes)):
            column = [row[dof] for row in pinv_rows]
            largest = max([abs(x) for x in column])
            # Round-off of the pseudo-inverse is taken out: an entry below 1e-9 of the largest is no
            # share, and one within 1e-9 of the largest is a full one (both thrusters of a pair).
            column_shares: list[float] = []
            for x in column:
                share = x / largest if largest > 0.0 else 0.0
                if abs(share) < 1e-9:
                    share = 0.0
                elif abs(abs(share) - 1.0) < 1e-9:
                    share = math.copysign(1.0, share)
                column_shares.append(share)
            shares.append(tuple(column_shares))
        self.shares: tuple[tuple[float, ...], ...] = tuple(shares)  # per controlled DOF, per thruster [-]

    def mix(self, demands: Sequence[float]) -> AllocationResult:
        """Thruster commands for the controlled DOFs' command demands (surge, sway, heave, yaw), each
        normalized: thruster i gets sum over the DOFs of share * demand, all scaled down together
        when one would exceed 1 in magnitude."""
        n = len(self.thrusters)
        raw = [0.0] * n
        for dof in range(len(self.controlled_axes)):
            demand = float(demands[dof])
            if demand != 0.0:
                share = self.shares[dof]
                for i in range(n):
                    raw[i] += share[i] * demand
        largest = max([abs(c) for c in raw])
        scale = 1.0 / largest if largest > 1.0 else 1.0
        commands: dict[str, float] = {}
        thrust: list[float] = []
        for i in range(n):
            command = raw[i] * scale if scale < 1.0 else raw[i]
            thruster = self.thrusters[i]
            commands[thruster.name] = command
            thrust.append(thruster.thrust_n(command))
        achieved = tuple([_dot(row, thrust) for row in self._matrix_rows])
        demanded = [0.0] * 6
        saturated: list[bool] = []
        for dof in range(len(self.controlled_axes)):
            demand = float(demands[dof])
            demanded[self.controlled_axes[dof]] = demand
            saturated.append(scale < 1.0 and demand != 0.0 and any([x != 0.0 for x in self.shares[dof]]))
        return AllocationResult(tuple(thrust), commands, tuple(demanded), achieved, scale, tuple(saturated))
