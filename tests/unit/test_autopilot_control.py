"""The Autopilot control period: faults, command period, computational delay, and a closed loop
on the thesis's decoupled 4-DOF model of the Gavia test rig (sec. 2.4, tables 5.3-5.7)."""

import math
from pathlib import Path

import numpy as np
import pytest
import yaml

from autopilot.core.allocation import configuration_matrix
from autopilot.core.autopilot import Autopilot, AutopilotConfig, DofControl, Fault, NavDelay
from auvbus.contract import Mode, NavValid
from auvbus.values import Nav, Reference
from autopilot.core.pid import PidGains
from autopilot.core.reference_models import ReferenceModelSpec

REPO = Path(__file__).resolve().parents[2]
SURGE, SWAY, HEAVE, YAW = range(4)
STEP = ReferenceModelSpec("step")


def gavia_thrusters() -> list[dict]:
    vehicle = yaml.safe_load((REPO / "vehicles" / "gavia_tested.yaml").read_text())
    return [
        {"name": name, **vehicle["thruster_models"][spec["model"]], **spec}
        for name, spec in vehicle["thrusters"].items()
    ]


def config(reference_model=STEP, **overrides) -> AutopilotConfig:
    position = PidGains(kp=40.0, ki=4.0, kd=120.0, derivative_filter_time_constant_s=0.2)
    heading = PidGains(kp=30.0, ki=3.0, kd=60.0, derivative_filter_time_constant_s=0.2)
    return AutopilotConfig(
        surge=DofControl(position, reference_model),
        sway=DofControl(position, reference_model),
        heave=DofControl(position, reference_model),
        yaw=DofControl(heading, reference_model),
        surge_speed=DofControl(PidGains(kp=60.0, ki=10.0), reference_model),
        **overrides,
    )


FAR = Reference(Mode.HOLD_POSE, pose_ned_m=(5.0, 5.0, 5.0), heading_rad=1.0)


def test_stale_navigation_zeroes_every_command_and_reports_the_fault():
    autopilot = Autopilot(config(nav_timeout_s=1.0), gavia_thrusters())
    out = autopilot.step(0.0, Nav(time_s=0.0), FAR)
    out = autopilot.step(0.5, None, None)
    assert out.fault == Fault.NONE
    assert any(abs(c) > 0.01 for c in out.commands.values())
    out = autopilot.step(1.5, None, None)  # newest navigation is 1.5 s old
    assert out.fault == Fault.STALE_NAV
    assert "1.500 s old" in out.fault_text
    assert out.commands == {name: 0.0 for name in autopilot.thruster_names}
    assert not any(d.enabled for d in out.dofs)
    out = autopilot.step(1.6, Nav(time_s=1.6), None)  # fresh navigation clears the fault
    assert out.fault == Fault.NONE
    assert any(abs(c) > 0.01 for c in out.commands.values())


def test_no_navigation_or_no_reference_is_a_fault_with_zero_commands():
    autopilot = Autopilot(config(), gavia_thrusters())
    out = autopilot.step(0.0, None, FAR)
    assert out.fault == Fault.STALE_NAV
    autopilot = Autopilot(config(), gavia_thrusters())
    out = autopilot.step(0.0, Nav(time_s=0.0), None)
    assert out.fault == Fault.NO_REFERENCE
    assert set(out.commands.values()) == {0.0}


def test_a_dof_without_valid_navigation_is_a_fault_that_leaves_the_others_controlled():
    """No position fix (nav_t valid bit 1 clear): surge and sway get no demand and the status says
    why (FAULT_NAV_INVALID), while heave and yaw are still controlled; the fix back clears it."""
    autopilot = Autopilot(config(), gavia_thrusters())
    no_fix = Nav(time_s=0.0, valid=int(NavValid.ALL & ~NavValid.POSITION))
    out = autopilot.step(0.0, no_fix, FAR)
    assert out.fault == Fault.NAV_INVALID
    assert out.fault_text == ("not controlled for want of valid navigation: surge (no position); "
                              "sway (no position)")
    assert [d.enabled for d in out.dofs] == [False, False, True, True]
    assert out.dofs[SURGE].demand == 0.0 and out.dofs[SWAY].demand == 0.0
    assert out.dofs[HEAVE].demand != 0.0 and out.dofs[YAW].demand != 0.0
    assert any(abs(c) > 0.01 for c in out.commands.values())
    out = autopilot.step(0.1, Nav(time_s=0.1), FAR)
    assert out.fault == Fault.NONE and out.fault_text == ""
    assert all(d.enabled for d in out.dofs)


def test_idle_gives_zero_commands_without_a_fault():
    autopilot = Autopilot(config(), gavia_thrusters())
    out = autopilot.step(0.0, Nav(time_s=0.0, position_ned_m=(3.0, 0.0, 1.0)), Reference(Mode.IDLE))
    assert out.fault == Fault.NONE
    assert set(out.commands.values()) == {0.0}
    assert not any(d.enabled for d in out.dofs)


def test_commands_are_held_between_updates_of_the_command_period():
    """Control period 0.1 s, command period 0.5 s: new commands at 0, 0.5, 1.0 s only."""
    smooth = ReferenceModelSpec(omega_n_rad_s=0.5)
    autopilot = Autopilot(config(reference_model=smooth, command_period_s=0.5), gavia_thrusters())
    held = None
    for k in range(11):
        t = k * 0.1
        out = autopilot.step(t, Nav(time_s=t), FAR)
        assert out.updated == (k % 5 == 0)
        if out.updated:
            held = out.commands
        assert out.commands == held
    assert autopilot.step(1.1, Nav(time_s=1.1), FAR).commands == held


def test_computational_delay_feeds_the_controller_old_navigation():
    """Table 6.3 delays (1.0 s surge/sway, 0.5 s heave/yaw): at t the surge measurement is the
    north position of t - 1.0 s and the heave measurement the depth of t - 0.5 s; the nav
    timeout (0.3 s) applies to the newest sample, not the delayed one."""
    delay = NavDelay(horizontal_s=1.0, vertical_s=0.5, heading_s=0.5)
    autopilot = Autopilot(config(nav_delay=delay, nav_timeout_s=0.3), gavia_thrusters())
    for k in range(31):
        t = k * 0.1
        sample = Nav(time_s=t, position_ned_m=(t, 0.0, 2.0 * t), depth_m=2.0 * t)
        out = autopilot.step(t, sample, FAR)
    assert out.fault == Fault.NONE
    assert out.dofs[SURGE].measured == pytest.approx(20 * 0.1, abs=1e-12)
    assert out.dofs[HEAVE].measured == pytest.approx(2.0 * 25 * 0.1, abs=1e-12)


def test_saturated_demand_is_flagged_and_does_not_wind_up_the_integrator():
    """Sway 100 m away on a vehicle that cannot move: the demand saturates the sway pair every
    period, so conditional integration keeps the integrator at zero and the demand stays
    exactly kp e (step reference, zero measured rate)."""
    autopilot = Autopilot(config(), gavia_thrusters())
    reference = Reference(Mode.HOLD_POSE, pose_ned_m=(0.0, 100.0, 0.0))
    for k in range(1000):
        out = autopilot.step(k * 0.1, Nav(time_s=k * 0.1), reference)
    sway = out.dofs[SWAY]
    assert sway.error == pytest.approx(100.0, abs=1e-12)
    assert sway.saturated
    assert sway.demand == pytest.approx(40.0 * 100.0, abs=1e-9)
    # the sway pair is at its full forward command: 2 x 22 N delivered
    assert out.allocation.achieved_wrench[1] == pytest.approx(44.0, abs=1e-9)


class DecoupledGavia:
    """Thesis sec. 2.4 model per DOF, (m + added) v' = tau - D v, with thrusters from the
    commands through the static curves and B; NED kinematics by the heading."""

    mass = np.array([63.0 + 0.05, 63.0 + 59.6, 63.0 + 59.6, 28.5 + 13.3])  # tables 5.3-5.7
    linear_damping = np.array([9.0, 12.0, 12.0, 12.0])

    def __init__(self, autopilot: Autopilot, disturbance: np.ndarray, heading_rad: float) -> None:
        self.thrusters = autopilot.allocator.thrusters
        self.b = configuration_matrix(self.thrusters)[[0, 1, 2, 5]]
        self.disturbance = disturbance
        self.eta = np.array([0.0, 0.0, 0.0, heading_rad])  # north, east, down, heading
        self.nu = np.zeros(4)  # u, v, w, r

    def nav(self, t: float) -> Nav:
        return Nav(
            time_s=t,
            position_ned_m=tuple(self.eta[:3]),
            depth_m=float(self.eta[2]),
            rpy_rad=(0.0, 0.0, math.remainder(self.eta[3], 2 * math.pi)),
            velocity_body_m_s=tuple(self.nu[:3]),
            angular_velocity_body_rad_s=(0.0, 0.0, self.nu[3]),
        )

    def advance(self, commands: dict[str, float], dt_s: float) -> None:
        thrust = np.array([t.thrust_n(commands[t.name]) for t in self.thrusters])
        tau = self.b @ thrust + self.disturbance
        self.nu += dt_s * (tau - self.linear_damping * self.nu) / self.mass
        c, s = math.cos(self.eta[3]), math.sin(self.eta[3])
        u, v, w, r = self.nu
        self.eta += dt_s * np.array([c * u - s * v, s * u + c * v, w, r])


def test_closed_loop_hold_pose_removes_constant_disturbances_and_turns_the_short_way():
    """5 N net buoyancy (up) and a 0.5 N m yaw moment: with integral action the pose error goes
    to zero (1e-3 m, 1e-3 rad after 120 s) and the steady demand balances the disturbance
    (heave +5 N, yaw -0.5 N m, 1e-2). From -170 deg to 170 deg the heading turns 20 deg
    through 180 deg, never towards 0 deg."""
    smooth = ReferenceModelSpec(omega_n_rad_s=0.4)
    autopilot = Autopilot(config(reference_model=smooth), gavia_thrusters())
    plant = DecoupledGavia(autopilot, np.array([0.0, 0.0, -5.0, 0.5]), math.radians(-170.0))
    reference = Reference(Mode.HOLD_POSE, pose_ned_m=(3.0, -2.0, 1.5),
                          heading_rad=math.radians(170.0))
    dt_s = 0.05
    for k in range(round(120.0 / dt_s)):
        out = autopilot.step(k * dt_s, plant.nav(k * dt_s), reference)
        plant.advance(out.commands, dt_s)
        assert abs(math.remainder(plant.eta[3], 2 * math.pi)) > math.radians(160.0)
    for dof in out.dofs:
        assert abs(dof.error) < 1e-3
        assert not dof.saturated
    assert out.dofs[HEAVE].demand == pytest.approx(5.0, abs=1e-2)
    assert out.dofs[YAW].demand == pytest.approx(-0.5, abs=1e-2)


def test_a_sway_pair_below_the_cg_integrates_the_error_it_can_remove():
    """The sway pair moved 0.08 m below the CG: it cannot give sway without roll, which the
    allocator leaves to the hull (roll is second to the controlled DOFs). A held 0.5 m sway
    error within the pair's capacity is therefore not saturation: the integrator grows by
    ki e dt every period (4 x 0.5 x 0.1 = 0.2 N; the first period has no dt, and a period's
    output holds the integral before its own increment, so 48 increments show after 50 periods)
    and the sway force is delivered in full."""
    thrusters = [dict(t, position_body_m=[t["position_body_m"][0], 0.0, 0.08]) if t["name"].startswith("sway")
                 else t for t in gavia_thrusters()]
    autopilot = Autopilot(config(), thrusters)
    reference = Reference(Mode.HOLD_POSE, pose_ned_m=(0.0, 0.5, 0.0), enable_surge=False, enable_heave=False,
                          enable_yaw=False)
    for k in range(50):
        out = autopilot.step(k * 0.1, Nav(time_s=k * 0.1), reference)
    sway = out.dofs[SWAY]
    assert not sway.saturated
    assert sway.demand == pytest.approx(40.0 * 0.5 + 48 * 4.0 * 0.5 * 0.1, abs=1e-9)
    assert out.allocation.achieved_wrench[1] == pytest.approx(sway.demand, abs=1e-9)


def test_thruster_weights_share_a_demand_in_inverse_proportion_where_thrusters_can_share_it():
    """Three lateral thrusters at x = 0.5, 0, -0.5 m: sway and yaw leave a null space, so a 9 N
    sway demand is shared. Equal weights give 3 N each; weight 4 on the middle one minimises
    T_f^2 + 4 T_m^2 + T_a^2 with T_f + T_m + T_a = 9 and no yaw (T_f = T_a): 4, 1 and 4 N. A weight
    for a thruster the vehicle does not have is an error."""
    tunnel = {"curve": "linear", "forward_max_n": 56.0, "backward_max_n": 56.0}
    thrusters = [{"name": name, "position_body_m": [x_m, 0.0, 0.0], "direction_body": [0.0, 1.0, 0.0], **tunnel}
                 for name, x_m in (("fore", 0.5), ("mid", 0.0), ("aft", -0.5))]
    for weights, expected in (({}, [3.0, 3.0, 3.0]), ({"mid": 4.0}, [4.0, 1.0, 4.0])):
        allocator = Autopilot(config(thruster_weights=weights), thrusters).allocator
        result = allocator.allocate([0.0, 9.0, 0.0, 0.0, 0.0, 0.0])
        np.testing.assert_allclose(result.thrust_n, expected, atol=1e-9)
    with pytest.raises(ValueError, match="stern"):
        Autopilot(config(thruster_weights={"stern": 2.0}), thrusters)
