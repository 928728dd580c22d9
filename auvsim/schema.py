"""Scenario and vehicle file schema (pydantic): units in field names, SI inside, frames NED/FRD.

Every model forbids unknown keys. `load_scenario` reads a scenario file, the vehicle file it
names and the overrides it gives, and returns a validated `ResolvedScenario`, or raises
`ScenarioError` naming the file, the field path and what was expected.
"""
from __future__ import annotations

import difflib
import math
import os
import re
import stat
import types
import typing
from pathlib import Path
from typing import Annotated, Literal, Optional

import numpy as np
import yaml
from pydantic import (BaseModel, BeforeValidator, ConfigDict, Field, NonNegativeFloat, NonNegativeInt,
                      PositiveFloat, ValidationError, ValidationInfo, field_validator, model_validator)

from auvsim.hull import cylinder_volume_m3, hull_bottom_depth_m, hull_volume_m3


def _numbers(n: int) -> BeforeValidator:
    """A list of exactly n numbers: a shorter or longer one says so (not 'field .2 missing')."""
    def check(v):
        if isinstance(v, (list, tuple)) and len(v) != n:
            raise ValueError(f"expected a list of {n} numbers, this one has {len(v)}")
        return v
    return BeforeValidator(check)


Vec3 = Annotated[tuple[float, float, float], _numbers(3)]
DOFS = ("surge", "sway", "heave", "roll", "pitch", "yaw")


class FieldError(ValueError):
    """A check across fields of one section, raised by its model validator: `path` is the field
    it is about, relative to that section, so the error names it ("thrusters.aft.model")."""

    def __init__(self, path: str, message: str):
        super().__init__(message)
        self.path = path


def _coerced_scalar(value, annotation) -> tuple[str, str] | None:
    """(path below the field, what is wrong) for a `value` of a field of type `annotation` that
    pydantic's lax mode would silently convert: a quoted number ("60"), a boolean for a number,
    or anything but true/false for a boolean ("yes", 1). Looks into tuples, lists, dicts and
    optionals (the path then names the item: "2", "stern"); None when fine (the type's own
    validation does the rest)."""
    origin = typing.get_origin(annotation)
    if origin is Annotated:
        return _coerced_scalar(value, typing.get_args(annotation)[0])
    if origin in (typing.Union, types.UnionType):
        if value is None:
            return None
        problems = [_coerced_scalar(value, a) for a in typing.get_args(annotation) if a is not type(None)]
        return None if not problems or None in problems else problems[0]
    if annotation is bool:
        return None if isinstance(value, (bool, np.bool_)) else ("", f"expected true or false, not {value!r}")
    if annotation in (int, float):
        if isinstance(value, (bool, np.bool_)):
            return "", f"expected a number, not {str(value).lower()}"
        if isinstance(value, str):
            try:
                float(value)
            except ValueError:
                return "", f"expected a number, not the text {value!r}"
            return "", f"expected a number, not the text {value!r}: remove the quotes"
        return None
    args = typing.get_args(annotation)
    items = []
    if origin in (tuple, list) and isinstance(value, (list, tuple)) and args:
        items = [(str(i), item, args[0] if origin is list or args[-1] is Ellipsis else args[min(i, len(args) - 1)])
                 for i, item in enumerate(value)]
    elif origin is dict and isinstance(value, dict) and len(args) == 2:
        items = [(str(key), item, args[1]) for key, item in value.items()]
    for where, item, item_type in items:
        problem = _coerced_scalar(item, item_type)
        if problem:
            return ".".join(p for p in (where, problem[0]) if p), problem[1]
    return None


class Strict(BaseModel):
    """Base of every file section: unknown keys, non-finite numbers (.inf, .nan) and values of the
    wrong YAML type (a quoted number, "yes" for a boolean) are errors."""
    model_config = ConfigDict(extra="forbid", frozen=True, allow_inf_nan=False)

    @field_validator("*", mode="before")
    @classmethod
    def _no_coercion(cls, value, info: ValidationInfo):
        problem = _coerced_scalar(value, cls.model_fields[info.field_name].annotation)
        if problem:
            raise FieldError(*problem)
        return value


# ----------------------------------------------------------------------------------- vehicle

class Hull(Strict):
    length_m: PositiveFloat = Field(description="hull length L [m]")
    diameter_m: PositiveFloat = Field(description="hull diameter D [m]")

    @model_validator(mode="after")
    def _torpedo(self) -> "Hull":
        if self.length_m <= self.diameter_m:
            raise FieldError("length_m", f"must be greater than diameter_m ({self.diameter_m:g} m): a torpedo hull")
        return self


class Inertia(Strict):
    """Principal moments about the CG (the diagonal of the inertia tensor in body axes)."""
    roll: PositiveFloat = Field(description="I_x about the CG [kg m^2]")
    pitch: PositiveFloat = Field(description="I_y about the CG [kg m^2]")
    yaw: PositiveFloat = Field(description="I_z about the CG [kg m^2]")

    @model_validator(mode="after")
    def _triangle(self) -> "Inertia":
        moments = {"roll": self.roll, "pitch": self.pitch, "yaw": self.yaw}
        for name, value in moments.items():
            a, b = (n for n in moments if n != name)
            if value > (moments[a] + moments[b]) * (1 + 1e-9):
                raise FieldError(name, f"{value:g} kg m^2 is more than {a} + {b} = {moments[a] + moments[b]:g} "
                                       f"kg m^2: no rigid body has such principal moments (each must be at most "
                                       f"the sum of the other two)")
        return self


class PerDof(Strict):
    surge: NonNegativeFloat = 0.0
    sway: NonNegativeFloat = 0.0
    heave: NonNegativeFloat = 0.0
    roll: NonNegativeFloat = 0.0
    pitch: NonNegativeFloat = 0.0
    yaw: NonNegativeFloat = 0.0


class AddedMass(Strict):
    method: Literal["table", "ellipse", "strip"] = Field(
        description="table: the values below; ellipse: prolate spheroid (Fossen); strip: 2D strip theory")
    coriolis: bool = Field(False, description="apply the added-mass Coriolis (Munk) terms C_A(nu_r)")
    table: Optional[PerDof] = Field(None, description="magnitudes of -X_udot ... [kg, kg m^2] (method: table)")

    @model_validator(mode="after")
    def _table_given(self) -> "AddedMass":
        if self.method == "table" and self.table is None:
            raise FieldError("table", "method 'table' needs a 'table' of added-mass magnitudes")
        return self


class DampingDof(Strict):
    linear: NonNegativeFloat = Field(0.0, description="linear damping [kg/s, or kg m^2/s for rotations]")
    quadratic: Optional[NonNegativeFloat] = Field(None, description="quadratic damping [kg/m, or kg m^2]")
    drag_coefficient: Optional[NonNegativeFloat] = Field(
        None, description="C_D; the plant computes 0.5 rho A C_D (eq. 2.29) instead of 'quadratic'")
    tuner: NonNegativeFloat = Field(1.0, description="quadratic tuner multiplier (thesis sec. 3.4.4) [-]")

    @model_validator(mode="after")
    def _one_quadratic(self) -> "DampingDof":
        if self.quadratic is not None and self.drag_coefficient is not None:
            raise ValueError("give either 'quadratic' or 'drag_coefficient', not both")
        return self


class Damping(Strict):
    surge: DampingDof
    sway: DampingDof
    heave: DampingDof
    roll: DampingDof
    pitch: DampingDof
    yaw: DampingDof
    surface_heave_damping_ratio: NonNegativeFloat = Field(
        1.0, description="surface (wave-making) heave damping while the hull pierces the surface, as the fraction "
                         "of critical damping of its heave mode at the waterline, 2 sqrt(rho g A_wp (m + Z_w')) "
                         "[-]; 0: none (README, Physics)")


class Lag(Strict):
    type: Literal["none", "first_order", "second_order"]
    time_constant_s: Optional[PositiveFloat] = None
    omega_n_rad_s: Optional[PositiveFloat] = None
    zeta: Optional[PositiveFloat] = None

    @model_validator(mode="after")
    def _params(self) -> "Lag":
        if self.type == "first_order" and self.time_constant_s is None:
            raise FieldError("time_constant_s", "a first_order lag needs time_constant_s")
        if self.type == "second_order" and (self.omega_n_rad_s is None or self.zeta is None):
            raise FieldError("omega_n_rad_s" if self.omega_n_rad_s is None else "zeta",
                             "a second_order lag needs omega_n_rad_s and zeta")
        return self


class ThrusterFields(Strict):
    """Fields of a thruster model; a thruster site may override any of them."""
    curve: Optional[Literal["linear", "quadratic", "table"]] = None
    forward_max_n: Optional[PositiveFloat] = Field(None, description="thrust at command +1 [N]")
    backward_max_n: Optional[PositiveFloat] = Field(None, description="thrust magnitude at command -1 [N]")
    table_points: Optional[list[tuple[float, float]]] = Field(None, description="[command, thrust N] pairs")
    dead_band: Optional[Annotated[float, Field(ge=0.0, lt=1.0)]] = None
    max_thrust_n: Optional[NonNegativeFloat] = None
    lag: Optional[Lag] = None
    rated_thrust_n: Optional[PositiveFloat] = None
    rated_power_w: Optional[NonNegativeFloat] = None
    max_rpm: Optional[NonNegativeFloat] = None


class ThrusterSite(ThrusterFields):
    model: Optional[str] = Field(None, description="name of an entry of thruster_models")
    position_body_m: Vec3 = Field(description="thruster site relative to the CG, body FRD [m]")
    direction_body: Vec3 = Field(description="unit vector of positive thrust, body FRD")

    @field_validator("direction_body")
    @classmethod
    def _unit(cls, v: Vec3) -> Vec3:
        n = math.sqrt(sum(c * c for c in v))
        if abs(n - 1.0) > 1e-6:
            raise ValueError(f"must be a unit vector (its norm is {n:.6g})")
        return v


class Thruster(Strict):
    """A thruster with its model merged in: what the plant and the autopilot read."""
    name: str
    position_body_m: Vec3
    direction_body: Vec3
    curve: Literal["linear", "quadratic", "table"]
    forward_max_n: Optional[PositiveFloat] = None
    backward_max_n: Optional[PositiveFloat] = None
    table_points: Optional[list[tuple[float, float]]] = None
    dead_band: Annotated[float, Field(ge=0.0, lt=1.0)] = 0.0
    max_thrust_n: NonNegativeFloat = 0.0
    lag: Lag = Lag(type="none")
    rated_thrust_n: PositiveFloat
    rated_power_w: NonNegativeFloat = 0.0
    max_rpm: NonNegativeFloat = 0.0

    @model_validator(mode="after")
    def _curve_params(self) -> "Thruster":
        if self.curve == "table":
            pts = self.table_points or []
            if len(pts) < 2:
                raise FieldError("table_points", "curve 'table' needs at least 2 [command, thrust_N] pairs")
            cs = [p[0] for p in pts]
            ts = [p[1] for p in pts]
            if any(b <= a for a, b in zip(cs, cs[1:])) or any(b <= a for a, b in zip(ts, ts[1:])):
                raise FieldError("table_points", "must increase strictly in command and thrust")
            if (0.0, 0.0) not in [(float(c), float(t)) for c, t in pts] or cs[0] < -1 or cs[-1] > 1:
                raise FieldError("table_points", "must lie in command [-1, 1] and pass through (0, 0)")
        elif self.forward_max_n is None or self.backward_max_n is None:
            raise FieldError("forward_max_n" if self.forward_max_n is None else "backward_max_n",
                             f"curve '{self.curve}' needs forward_max_n and backward_max_n")
        return self

    def as_plant_dict(self) -> dict:
        return self.model_dump(mode="json")


MASS_BAND = (0.1, 2.0)  # mass_kg within (x ellipsoid's water, x cylinder's water): see Vehicle._check_mass
THRUSTER_MARGIN_M = 0.5  # how far outside the hull (brackets, a stern propeller) a thruster may sit


class Vehicle(Strict):
    name: str
    description: str = ""
    hull: Hull
    mass_kg: PositiveFloat
    inertia_kgm2: Inertia
    centre_of_buoyancy_body_m: Vec3 = Field(description="CB relative to CG, body FRD [m] (negative z: above)")
    net_buoyancy_n: float = Field(description="B - W when fully submerged [N]; > 0 floats")
    added_mass: AddedMass
    damping: Damping
    thruster_models: dict[str, ThrusterFields] = {}
    thrusters: dict[str, ThrusterSite]

    @model_validator(mode="after")
    def _consistent(self, info: ValidationInfo) -> "Vehicle":
        self._check_mass((info.context or {}).get("water_density_kg_m3"))
        for name, site in self.thrusters.items():
            if site.model is not None and site.model not in self.thruster_models:
                raise FieldError(f"thrusters.{name}.model", f"'{site.model}' is not in thruster_models; expected one "
                                 f"of: {', '.join(self.thruster_models) or 'none defined'}")
        if not self.thrusters:
            raise FieldError("thrusters", "at least one thruster is needed")
        half_length, radius = self.hull.length_m / 2, self.hull.diameter_m / 2
        for name, site in self.thrusters.items():
            x, y, z = site.position_body_m
            if abs(x) > half_length + THRUSTER_MARGIN_M:
                raise FieldError(f"thrusters.{name}.position_body_m",
                                 f"{abs(x):g} m {'fore' if x > 0 else 'aft'} of the CG is off the hull: expected at "
                                 f"most half the hull length ({half_length:g} m) plus {THRUSTER_MARGIN_M:g} m (body "
                                 f"FRD, origin at the CG, the hull centred on it)")
            if math.hypot(y, z) > radius + THRUSTER_MARGIN_M:
                raise FieldError(f"thrusters.{name}.position_body_m",
                                 f"{math.hypot(y, z):g} m from the hull's axis is off the hull: expected at most its "
                                 f"radius ({radius:g} m) plus {THRUSTER_MARGIN_M:g} m")
        if self.centre_of_buoyancy_body_m[2] > 0.0:
            raise FieldError("centre_of_buoyancy_body_m",
                             f"z = {self.centre_of_buoyancy_body_m[2]:g} m puts the centre of buoyancy below the CG "
                             f"(body FRD: z is down): a submerged hull with its CB below its CG is unstable in roll "
                             f"and pitch; expected z <= 0 (negative: CB above the CG)")
        return self

    def _check_mass(self, rho: Optional[float]) -> None:
        """The mass must be of the order of the water the hull displaces, to catch a unit typed
        wrong (a hull size in cm: 10^4-10^6 times the volume; a mass in g: 1000 times): between a
        tenth of the hull ellipsoid's water (an open-frame vehicle's L x D is its envelope: a
        Girona 500, 1.5 x 1.0 m, weighs 140 kg against 785 kg) and twice its circumscribed
        cylinder's. A vehicle file alone is checked in fresh water; in a scenario, in the
        scenario's water (the load passes environment.water_density_kg_m3 as validation context)."""
        where = "the scenario's environment.water_density_kg_m3" if rho is not None else \
            "a vehicle file alone is checked in fresh water"
        rho = 1000.0 if rho is None else rho
        L, D = self.hull.length_m, self.hull.diameter_m
        ellipsoid, cylinder = rho * hull_volume_m3(L, D), rho * cylinder_volume_m3(L, D)
        low, high = MASS_BAND[0] * ellipsoid, MASS_BAND[1] * cylinder
        if not low <= self.mass_kg <= high:
            what = "less than a tenth of" if self.mass_kg < low else "more than twice"
            raise FieldError("mass_kg", f"{self.mass_kg:g} kg is {what} the water the hull displaces: hull "
                                        f"{L:g} x {D:g} m (hull.length_m x hull.diameter_m) displaces "
                                        f"{ellipsoid:.3g} kg as its ellipsoid (rho pi/6 L D^2) and {cylinder:.3g} kg "
                                        f"as a cylinder (rho pi/4 L D^2) at rho = {rho:g} kg/m^3 ({where}); "
                                        f"expected {low:.3g} to {high:.3g} kg (a tenth of the ellipsoid's to twice "
                                        f"the cylinder's): is a hull size in cm or the mass in g?")

    def resolved_thrusters(self) -> list[Thruster]:
        out = []
        for name, site in self.thrusters.items():
            merged: dict = {}
            if site.model is not None:
                merged.update(self.thruster_models[site.model].model_dump(exclude_none=True))
            merged.update(site.model_dump(exclude_none=True, exclude={"model"}))
            try:
                out.append(Thruster(name=name, **merged))
            except ValidationError as e:
                raise _PathError(f"thrusters.{name}", e) from None
        return out


# ---------------------------------------------------------------------------------- scenario

class VehicleRef(Strict):
    file: str = Field(description="vehicle file (*.yaml or *.yml), relative to the scenario file; or a bare name "
                                  "(gavia_tested), looked for next to the scenario, then in the shipped vehicles/")
    overrides: dict = Field({}, description="values merged over the vehicle file (same structure)")


WATER_DENSITY_RANGE_KG_M3 = (900.0, 1300.0)  # any water a vehicle dives in, fresh (1000) to brine


class Environment(Strict):
    water_density_kg_m3: PositiveFloat = 1000.0
    gravity_m_s2: PositiveFloat = 9.81
    current_ned_m_s: Vec3 = (0.0, 0.0, 0.0)
    seabed_depth_m: PositiveFloat = 50.0
    seabed_friction: NonNegativeFloat = Field(
        0.5, description="sliding friction coefficient between hull and seabed [-] (the hull rests on and "
                         "slides over the flat seabed through MuJoCo's soft contact); ASSUMPTION: 0.5, a hull "
                         "on sand, not measured")

    @model_validator(mode="after")
    def _water(self) -> "Environment":
        lo, hi = WATER_DENSITY_RANGE_KG_M3
        if not lo <= self.water_density_kg_m3 <= hi:
            raise FieldError("water_density_kg_m3",
                             f"{self.water_density_kg_m3:g} kg/m^3 is not the density of water: expected "
                             f"{lo:g} to {hi:g} kg/m^3 (fresh water about 1000, sea water about 1025; a value "
                             f"near 1 is in g/cm^3 or t/m^3)")
        return self


class InitialState(Strict):
    position_ned_m: Vec3 = (0.0, 0.0, 0.0)
    rpy_deg: Vec3 = (0.0, 0.0, 0.0)
    velocity_body_m_s: Vec3 = (0.0, 0.0, 0.0)
    angular_velocity_body_rad_s: Vec3 = (0.0, 0.0, 0.0)

    @model_validator(mode="after")
    def _angles(self) -> "InitialState":
        for i, (name, angle) in enumerate(zip(("roll", "pitch", "yaw"), self.rpy_deg)):
            if abs(angle) > 360.0:
                raise FieldError(f"rpy_deg.{i}", f"{name} {angle:g} deg is more than a turn: expected an angle "
                                                 f"in degrees within -360 to 360 (as references' heading_deg); "
                                                 f"more turns give the same attitude, so this is a typo")
        return self


class _Sensor(Strict):
    sample_period_s: NonNegativeFloat = Field(0.0, description="zero-order hold period [s]; 0 = every physics step")
    delay_s: NonNegativeFloat = Field(0.0, description="transport delay [s]")
    enabled: bool = Field(True, description="false: the vehicle has no such sensor (its AUV_NAV valid bit stays "
                                            "clear; the autopilot differentiates position where it lacks rates)")

    def si(self) -> dict:
        """The plant's sensor config, SI units."""
        resolution, noise_std = self._resolution_and_noise_si()
        return dict(sample_period_s=self.sample_period_s, delay_s=self.delay_s, enabled=self.enabled,
                    resolution=resolution, noise_std=noise_std)

    def _resolution_and_noise_si(self) -> tuple[float, float]:
        raise NotImplementedError


class LinearSensor(_Sensor):
    resolution_m: NonNegativeFloat = 0.0
    noise_std_m: NonNegativeFloat = 0.0

    def _resolution_and_noise_si(self) -> tuple[float, float]:
        return self.resolution_m, self.noise_std_m


class AngleSensor(_Sensor):
    resolution_deg: NonNegativeFloat = 0.0
    noise_std_deg: NonNegativeFloat = 0.0

    def _resolution_and_noise_si(self) -> tuple[float, float]:
        return math.radians(self.resolution_deg), math.radians(self.noise_std_deg)


class VelocitySensor(_Sensor):
    resolution_m_s: NonNegativeFloat = 0.0
    noise_std_m_s: NonNegativeFloat = 0.0

    def _resolution_and_noise_si(self) -> tuple[float, float]:
        return self.resolution_m_s, self.noise_std_m_s


class RateSensor(_Sensor):
    resolution_deg_s: NonNegativeFloat = 0.0
    noise_std_deg_s: NonNegativeFloat = 0.0

    def _resolution_and_noise_si(self) -> tuple[float, float]:
        return math.radians(self.resolution_deg_s), math.radians(self.noise_std_deg_s)


class Sensors(Strict):
    """Ideal by default; thesis table 6.3: 0.1 m, 0.6 deg, 250 ms delay, 0.01 s rate."""
    position: LinearSensor = LinearSensor()
    depth: LinearSensor = LinearSensor()
    altitude: LinearSensor = LinearSensor()
    attitude: AngleSensor = AngleSensor()
    heading: AngleSensor = AngleSensor()
    velocity: VelocitySensor = VelocitySensor()
    angular_velocity: RateSensor = RateSensor()


# MuJoCo's default contact time constant (solref) is 0.02 s, and MuJoCo needs it at least twice
# the timestep (a shorter one is raised to 2 timesteps: a softer seabed). The plant's MJCF keeps it.
MAX_PHYSICS_TIMESTEP_S = 0.01


class Clock(Strict):
    mode: Literal["lockstep", "realtime"] = "lockstep"
    control_period_s: PositiveFloat = 0.01
    physics_timestep_s: PositiveFloat = 0.005
    integrator: Literal["RK4", "Euler"] = Field(
        "RK4", description="MuJoCo's integrator. RK4 is fourth order in the velocities, but MuJoCo 2.2 updates the "
                           "attitude quaternion to second order: in 3-D rotation the error falls 4-fold per halved "
                           "step (measured: about 7e-7 over 20 s at 5 ms). Euler is first order")
    realtime_factor: PositiveFloat = Field(1.0, description="real-time mode: simulated seconds per wall second")
    ack_timeout_s: PositiveFloat = Field(10.0, description="wall time a lockstep participant may take per tick")
    keep_cpu_awake: bool = Field(
        True, description="real-time mode: pin the plant's tick loop to one CPU and keep that CPU from halting "
                          "between ticks with a spinning SCHED_IDLE thread (the CPU shows 100 % busy). On a "
                          "virtual machine a halted CPU may be run again tens of ms late, a missed tick (measured "
                          "here, 10 min at 100 Hz: the longest period 173 ms without it, 33 to 92 ms in three runs "
                          "with it, the hypervisor pausing the whole machine)")
    lockstep_cpus: Literal["one", "any"] = Field(
        "one", description="lockstep: run the plant, logger and participants on one CPU ('one') or wherever the "
                           "scheduler puts them ('any'). A lockstep tick is a ping-pong between the plant and the "
                           "participants, so little of it runs in parallel, while a wake-up on another CPU is costly "
                           "on a virtual machine (2 vCPUs, 100 Hz closed loop: 47x real time on one CPU, 31x spread)")

    @model_validator(mode="after")
    def _multiple(self) -> "Clock":
        if self.physics_timestep_s > MAX_PHYSICS_TIMESTEP_S * (1 + 1e-9):
            raise FieldError("physics_timestep_s",
                             f"{self.physics_timestep_s:g} s is too long a physics step: expected at most "
                             f"{MAX_PHYSICS_TIMESTEP_S:g} s, half the time constant of MuJoCo's soft contact "
                             f"(solref 0.02 s, which the plant keeps for the hull on the seabed; MuJoCo needs it "
                             f"at least twice the step, else it softens the contact); the shipped scenarios use "
                             f"0.005 s, MuJoCo's own default is 0.002 s")
        n = self.control_period_s / self.physics_timestep_s
        if n < 1 - 1e-9 or abs(n - round(n)) > 1e-6:
            raise FieldError("control_period_s", f"must be a whole multiple of physics_timestep_s "
                                                 f"({self.physics_timestep_s:g} s)")
        # Given means different from the default, as for realtime_factor below: a resolved
        # scenario written back out lists every default.
        if self.mode == "lockstep" and not self.keep_cpu_awake:
            raise FieldError("keep_cpu_awake", "is unused: clock.mode is 'lockstep', and only 'realtime' sleeps "
                                               "between ticks (set clock.mode: realtime, or remove keep_cpu_awake)")
        default = type(self).model_fields["realtime_factor"].default
        if self.mode == "lockstep" and self.realtime_factor != default:
            raise FieldError("realtime_factor", f"{self.realtime_factor:g} is unused: clock.mode is 'lockstep', "
                                                f"which runs as fast as the participants answer, and only "
                                                f"'realtime' paces the run by realtime_factor (set clock.mode: "
                                                f"realtime, or remove realtime_factor)")
        return self


class Processes(Strict):
    plant: Literal["internal", "external"] = "internal"
    commander: Literal["open_loop", "autopilot", "none", "external"] = Field(
        "open_loop", description="what sends AUV_THRUSTER_CMD")
    references: Literal["scripted", "none", "external", "planner"] = Field(
        "none", description="what sends AUV_REFERENCE: the scenario's 'references' schedule, nothing, or a process "
                            "of your own; planner: the mission planner flies the 'mission' section")
    external_timeout_s: PositiveFloat = Field(
        30.0, description="wall time to wait for an external role's first heartbeat, and the longest silence "
                          "allowed after it (an external plant)")
    tick_on: Literal["sim_clock", "nav"] = Field(
        "sim_clock", description="what makes a tick for the processes the launcher runs: the plant's SIM_CLOCK, "
                                 "or (real time only) each new AUV_NAV, for a real vehicle or a plant of your own "
                                 "that publishes no simulation clock")

    def external_roles(self) -> list[str]:
        """Names an external process must use in its AUV_HEARTBEAT (and SIM_ACK, in lockstep)."""
        return ([EXTERNAL_ROLE_NAMES["plant"]] if self.plant == "external" else []) + \
            ([EXTERNAL_ROLE_NAMES["commander"]] if self.commander == "external" else []) + \
            ([EXTERNAL_ROLE_NAMES["references"]] if self.references == "external" else [])


# The participant / heartbeat name of a role played by a process of your own.
EXTERNAL_ROLE_NAMES = {"plant": "plant", "commander": "autopilot", "references": "planner"}


class ReferenceModelConfig(Strict):
    kind: Literal["second_order", "first_order", "step"] = Field(
        "step", description="second_order: eq. 3.1; first_order: 1/(T s + 1) (eqs. 6.1-6.3); step")
    omega_n_rad_s: PositiveFloat = 0.5
    zeta: PositiveFloat = 1.0
    max_rate: Optional[PositiveFloat] = Field(None, description="second order: rate limit [m/s or rad/s]")
    max_acceleration: Optional[PositiveFloat] = Field(None, description="second order: [m/s^2 or rad/s^2]")
    time_constant_s: PositiveFloat = 10.0


class DofGains(Strict):
    """PID of one DOF. Units: position DOFs kp [N/m], ki [N/(m s)], kd [N s/m]; yaw kp [N m/rad],
    ki [N m/(rad s)], kd [N m s/rad]; surge_speed kp [N/(m/s)], ki [N/m], kd [N s^2/m]."""
    kp: NonNegativeFloat = 0.0
    ki: NonNegativeFloat = 0.0
    kd: NonNegativeFloat = 0.0
    derivative_filter_s: NonNegativeFloat = Field(0.0, description="low-pass time constant on the measured rate [s]")
    max_demand: Optional[PositiveFloat] = Field(None, description="limit of |demand| [N or N m]; none: thrusters' limit")
    reference: ReferenceModelConfig = ReferenceModelConfig()


class ComputationalDelay(Strict):
    """Delay of the navigation the autopilot works on (thesis table 6.3: 1.0 s surge/sway, 0.5 s heave/yaw)."""
    horizontal_s: NonNegativeFloat = 0.0
    vertical_s: NonNegativeFloat = 0.0
    heading_s: NonNegativeFloat = 0.0


class AutopilotDofs(Strict):
    surge: DofGains = DofGains()
    sway: DofGains = DofGains()
    heave: DofGains = DofGains()
    yaw: DofGains = DofGains()
    surge_speed: DofGains = DofGains()


class Autopilot(Strict):
    dofs: AutopilotDofs = AutopilotDofs()
    nav_timeout_s: PositiveFloat = Field(1.0, description="navigation older than this: zero commands and a fault")
    command_period_s: NonNegativeFloat = Field(0.0, description="time between command updates; 0 = every tick")
    computational_delay: ComputationalDelay = ComputationalDelay()
    thruster_weights: dict[str, PositiveFloat] = Field(
        {}, description="allocation cost of thrust squared per thruster name (default 1): where thrusters can "
                        "share a demand (a null space), each takes a share in inverse proportion to its weight")
    output: Literal["force", "command"] = Field(
        "force", description="what a DOF's PID puts out: 'force' (a force [N] or moment [N m], allocated to the "
                             "thrusters and turned into commands through their inverse thrust curves) or 'command' "
                             "(the thesis's servo output, sec. 3.4.2: a normalized command, servo degrees / 90, sent "
                             "to the thrusters acting in that DOF without inverting their thrust curves; gains are "
                             "then per unit of command, e.g. kp [1/m] = the thesis's P / 90, and max_demand at most 1)")
    track_line_feedforward: bool = Field(
        False, description="track_line: feed the moving target point's velocity forward to the reference models, "
                           "so the reference follows the point without lag and the D term no longer brakes against "
                           "the motion (without it, and without integral action, the vehicle trails the point by "
                           "about (kd * speed + drag) / kp plus the reference model's own lag; with it by drag / "
                           "kp); the point then slows down to stop at the end of the line, no harder than the surge "
                           "and sway reference models' max_acceleration and, near the end, in proportion to the "
                           "distance left, so that the reference does not run past the end")

    @model_validator(mode="after")
    def _command_limits(self) -> "Autopilot":
        if self.output == "command":
            for dof in ("surge", "sway", "heave", "yaw", "surge_speed"):
                limit = getattr(self.dofs, dof).max_demand
                if limit is not None and limit > 1.0:
                    raise FieldError(f"dofs.{dof}.max_demand", f"with output 'command' the demand is a normalized "
                                     f"command: expected at most 1, got {limit:g}")
        return self


class DofEnables(Strict):
    surge: bool = True
    sway: bool = True
    heave: bool = True
    yaw: bool = True


REFERENCE_MODE_FIELDS = ("pose_ned_m", "heading_deg", "line_start_ned_m", "line_end_ned_m", "speed_m_s",
                         "heading_policy")  # what each reference mode reads (ReferenceStep._line)


class ReferenceStep(Strict):
    """One entry of a scripted reference schedule (autopilot_reference_t), from t_s on."""
    t_s: NonNegativeFloat
    mode: Literal["idle", "hold_pose", "track_line", "surge_speed"]
    pose_ned_m: Vec3 = Field((0.0, 0.0, 0.0), description="hold_pose: north, east, depth; surge_speed: [2] depth")
    heading_deg: Annotated[float, Field(ge=-360.0, le=360.0)] = 0.0
    line_start_ned_m: Vec3 = (0.0, 0.0, 0.0)
    line_end_ned_m: Vec3 = (0.0, 0.0, 0.0)
    speed_m_s: float = 0.0
    heading_policy: Literal["hold", "along_line"] = "hold"
    enable: DofEnables = DofEnables()

    @model_validator(mode="after")
    def _line(self) -> "ReferenceStep":
        # What autopilot/core/guidance.py does with a line: it moves a target point from
        # line_start_ned_m towards line_end_ned_m at max(speed_m_s, 0), and a line shorter than
        # 1e-6 m horizontally has no direction (it holds line_end_ned_m, along_line falls back to
        # heading_deg). surge_speed takes any finite speed (negative: astern).
        used = {"idle": set(), "hold_pose": {"pose_ned_m", "heading_deg"},
                "track_line": {"line_start_ned_m", "line_end_ned_m", "speed_m_s", "heading_policy", "heading_deg"},
                "surge_speed": {"pose_ned_m", "heading_deg", "speed_m_s"}}[self.mode]
        # A field counts as given when it differs from its default: a dump of a valid entry
        # (references.json, which the scripted references read back) holds every field.
        unused = sorted(f for f in set(REFERENCE_MODE_FIELDS) - used
                        if getattr(self, f) != type(self).model_fields[f].default)
        if unused:
            raise FieldError(unused[0], f"mode {self.mode} does not use {', '.join(unused)} (it uses "
                                        f"{', '.join(sorted(used)) or 'none of the pose, line or speed fields'}); "
                                        f"remove it or choose the mode that does")
        if self.mode != "track_line":
            return self
        if not self.speed_m_s > 0.0:
            raise FieldError("speed_m_s", f"track_line needs a speed > 0 (got {self.speed_m_s:g}): the autopilot "
                                          f"moves its target along the line at this speed and treats a negative one "
                                          f"as 0, so the target would stay where the vehicle joins the line")
        (n0, e0, _), (n1, e1, _) = self.line_start_ned_m, self.line_end_ned_m
        if math.hypot(n1 - n0, e1 - e0) <= 1e-6:
            raise FieldError("line_end_ned_m", "track_line needs a line of non-zero horizontal length: "
                                               "line_start_ned_m and line_end_ned_m have the same north and east, so "
                                               "the line has no direction (the autopilot would just hold "
                                               "line_end_ned_m); use mode hold_pose to hold a point or change depth")
        return self


class OpenLoopStep(Strict):
    t_s: NonNegativeFloat = Field(description="time from which these commands hold [s]")
    commands: dict[str, Annotated[float, Field(ge=-1.0, le=1.0)]] = Field(
        description="thruster name -> normalized command [-1, 1]; unnamed thrusters keep their value")


class OpenLoop(Strict):
    schedule: list[OpenLoopStep] = Field(min_length=1)
    stop_commands_after_s: Optional[PositiveFloat] = Field(
        None, description="fault injection: stop publishing commands after this time (watchdog tests)")

    @model_validator(mode="after")
    def _increasing(self) -> "OpenLoop":
        ts = [s.t_s for s in self.schedule]
        for i, (a, b) in enumerate(zip(ts, ts[1:]), 1):
            if b <= a:
                raise FieldError(f"schedule.{i}.t_s", f"times t_s must increase strictly ({b:g} s follows {a:g} s)")
        return self


# ---------------------------------------------------------------------------------- mission
# The `mission` section (processes.references: planner): thesis case study 1 (sec. 6.1) as data.
# mission_planner/config.py maps it onto the planner core's MissionConfig. NED world frame with
# its origin at the simulation's origin; positions are (north, east) [m], POIs lie on the seabed
# (environment.seabed_depth_m); headings in degrees from north clockwise.

Fraction = Annotated[float, Field(ge=0.0, le=1.0)]
Overlap = Annotated[float, Field(ge=0.0, lt=1.0)]
FieldOfView = Annotated[float, Field(gt=0.0, lt=180.0)]
Vec2 = Annotated[tuple[float, float], _numbers(2)]


class MissionOrigin(Strict):
    """Where the local NED origin (0, 0) is on the globe: for display only."""
    latitude_deg: Optional[Annotated[float, Field(ge=-90.0, le=90.0)]] = None
    longitude_deg: Optional[Annotated[float, Field(ge=-180.0, le=180.0)]] = None

    @model_validator(mode="after")
    def _both(self) -> "MissionOrigin":
        if (self.latitude_deg is None) != (self.longitude_deg is None):
            raise ValueError("give both latitude_deg and longitude_deg, or neither")
        return self


class MissionTransit(Strict):
    depth_m: NonNegativeFloat = Field(description="depth of dive, transits and (by default) the survey [m]")
    speed_m_s: PositiveFloat = Field(description="along-track speed of transits (and by default the survey) [m/s]")


class MissionArea(Strict):
    """An oriented rectangle on the seabed."""
    center_ne_m: Vec2 = Field(description="centre (north, east) [m]")
    length_m: PositiveFloat = Field(description="side along heading_deg [m]")
    width_m: PositiveFloat = Field(description="side across heading_deg [m]")
    heading_deg: float = Field(0.0, description="direction of the length side, from north clockwise [deg]")


class MissionSurvey(Strict):
    """Lawnmower over the area with a swath sensor that finds the hidden targets."""
    area: MissionArea
    swath_width_m: PositiveFloat = Field(description="full swath of the search sensor [m]; lanes spaced "
                                                     "swath * (1 - overlap) or less")
    overlap: Overlap = 0.1
    depth_m: Optional[NonNegativeFloat] = Field(None, description="default: transit.depth_m")
    speed_m_s: Optional[PositiveFloat] = Field(None, description="default: transit.speed_m_s")


class MissionDetection(Strict):
    """Seeded detection model of the survey: each pass abeam within half the swath detects a
    not-yet-found target with this probability (mission_planner/core/detection.py)."""
    probability: Fraction = 1.0
    swath_width_m: Optional[PositiveFloat] = Field(None, description="default: survey.swath_width_m")
    position_noise_std_m: NonNegativeFloat = Field(0.0, description="std of the reported north and east [m]")
    seed: Optional[NonNegativeInt] = Field(None, description="default: the scenario's seed")


class MissionPoint(Strict):
    id: NonNegativeInt
    position_ne_m: Vec2 = Field(description="(north, east) on the seabed [m]")


class MissionRectangle(Strict):
    """The rectangle mapped around each POI (centred on it)."""
    length_m: PositiveFloat = Field(20.0, description="side along heading_deg [m]")
    width_m: PositiveFloat = Field(4.0, description="side across heading_deg [m]")
    heading_deg: float = Field(0.0, description="direction of the length side, from north clockwise [deg]")


class MissionCamera(Strict):
    """Downward camera; mapping at altitude_m above the seabed or at depth_m (give one)."""
    fov_along_deg: FieldOfView = Field(description="full field of view along the vehicle [deg]")
    fov_across_deg: FieldOfView = Field(description="full field of view across the vehicle [deg]")
    altitude_m: Optional[PositiveFloat] = Field(None, description="mapping altitude above the seabed [m]")
    depth_m: Optional[NonNegativeFloat] = Field(None, description="or the mapping depth [m]")
    overlap: Overlap = Field(0.2, description="of adjacent lanes' footprints [0, 1)")
    max_altitude_m: Optional[PositiveFloat] = Field(
        None, description="images above this altitude do not count; default 1.25 x the mapping altitude [m]")
    cell_size_m: Optional[PositiveFloat] = Field(
        None, description="coverage raster cell; default a tenth of the footprint's smaller side [m]")

    @model_validator(mode="after")
    def _one_height(self) -> "MissionCamera":
        if (self.altitude_m is None) == (self.depth_m is None):
            raise ValueError("give exactly one of altitude_m and depth_m")
        if self.max_altitude_m is not None and self.altitude_m is not None \
                and self.max_altitude_m < self.altitude_m:
            raise FieldError("max_altitude_m", f"must be >= altitude_m ({self.altitude_m:g} m)")
        return self


class MissionLanes(Strict):
    policy: Literal["turn_on_spot", "sway_between_lanes"] = Field(
        "turn_on_spot", description="turn_on_spot: surge along lanes, rotate 180 deg, sway to the next lane; "
                                    "sway_between_lanes: one heading, lanes flown by sway")
    speed_m_s: PositiveFloat = Field(0.3, description="mapping speed along lanes and transfers [m/s]")


class MissionTolerances(Strict):
    """A leg is reached when all three hold for settle_time_s."""
    position_m: PositiveFloat = Field(0.5, description="horizontal distance to the leg's end [m]")
    depth_m: PositiveFloat = 0.3
    heading_deg: PositiveFloat = 5.0
    settle_time_s: NonNegativeFloat = 2.0


class MissionLegTimeout(Strict):
    """A leg times out after fixed_s + scale * (its nominal duration, length / speed)."""
    fixed_s: PositiveFloat = 60.0
    scale: NonNegativeFloat = 2.0


class Mission(Strict):
    origin: MissionOrigin = MissionOrigin()
    transit: MissionTransit
    survey: Optional[MissionSurvey] = Field(None, description="none: map the known pois only")
    detection: MissionDetection = MissionDetection()
    hidden_targets: list[MissionPoint] = Field([], description="seabed targets the survey may find")
    pois: list[MissionPoint] = Field([], description="points of interest known before the mission")
    rectangle: MissionRectangle = MissionRectangle()
    camera: MissionCamera
    lanes: MissionLanes = MissionLanes()
    tolerances: MissionTolerances = MissionTolerances()
    leg_timeout: MissionLegTimeout = MissionLegTimeout()
    end_action: Literal["surface", "return"] = Field(
        "surface", description="surface where mapping ended, or transit home to (0, 0) and surface there")
    surface_depth_m: NonNegativeFloat = Field(0.0, description="depth the end action ascends to [m]")

    @model_validator(mode="after")
    def _consistent(self) -> "Mission":
        for what, points in (("pois", self.pois), ("hidden_targets", self.hidden_targets)):
            ids = [p.id for p in points]
            if len(set(ids)) != len(ids):
                raise FieldError(what, "ids must be unique")
        if self.hidden_targets and self.survey is None:
            raise FieldError("hidden_targets", "hidden_targets need a survey section to be found")
        return self


class TrackingLimits(Strict):
    surge_m: Optional[PositiveFloat] = None
    sway_m: Optional[PositiveFloat] = None
    heave_m: Optional[PositiveFloat] = None
    yaw_deg: Optional[PositiveFloat] = None


class Success(Strict):
    """Pass/fail of a run beyond finishing: any criterion not met fails it (metrics.json says which)."""
    coverage_min: Optional[Fraction] = Field(None, description="every POI's camera coverage (true trajectory)")
    mapping_cross_track_rms_max_m: Optional[PositiveFloat] = Field(
        None, description="RMS cross-track error (true trajectory) on mapping lanes [m]")
    tracking_rms_max: Optional[TrackingLimits] = Field(None, description="autopilot error RMS per DOF")


# The autopilot loops each reference mode runs, and the scenario sensor behind each nav_t bit a
# loop measures with (autopilot.core.guidance.MEASURED_WITH; the heading alone makes
# VALID_ATTITUDE, roll and pitch being 0 without an attitude sensor).
MODE_LOOPS = {"hold_pose": ("surge", "sway", "heave", "yaw"), "track_line": ("surge", "sway", "heave", "yaw"),
              "surge_speed": ("surge_speed", "heave", "yaw")}
SENSOR_OF_BIT = {1: "position", 2: "depth", 8: "heading", 16: "velocity"}  # nav_t VALID_* -> sensors.<name>


# The plant reads the seed as a signed 64-bit integer (plant_mujoco's vehicle_config.cpp) and counts
# time in int64 microseconds (utime): a duration beyond 2^63 - 1 us overflowed its tick count.
INT64_MAX = 2**63 - 1
MAX_DURATION_S = INT64_MAX // 10**6  # 9.22e12 s: duration_s in us fits an int64


# Cells of one POI rectangle's coverage raster. Measured (mission_planner.core.CoverageGrid, the
# demo's 20 x 4 m rectangle mapped in two lanes at 0.3 m/s and 20 Hz, 2666 poses, footprint 2.33
# x 3.19 m): the metrics' one-shot coverage takes 0.75 s at 89 000 cells, 1.6 s at 200 000 and
# 7.8 s at 800 000 (about 8 us a cell: each cell is tested by the ~150 poses that overfly it), and
# the planner's live step 0.37 ms at 89 000 cells against 0.18 ms at the default 1548. A budget of
# 100 000 keeps the metrics of such a rectangle near a second; the default cell gives 1548.
MAX_COVERAGE_CELLS = 100_000


def coverage_cells(length_m: float, width_m: float, cell_size_m: float) -> int:
    """Cells of a rectangle's coverage raster, as mission_planner.core.CoverageGrid makes it."""
    return max(1, math.ceil(length_m / cell_size_m - 1e-9)) * max(1, math.ceil(width_m / cell_size_m - 1e-9))


class Scenario(Strict):
    name: Annotated[str, Field(pattern=r"^[A-Za-z0-9_.-]+$")]
    description: str = ""
    seed: int = Field(0, description="0 ... 2^63 - 1 (the plant's seed is a signed 64-bit integer)")
    duration_s: PositiveFloat
    vehicle: VehicleRef
    environment: Environment = Environment()
    initial_state: InitialState = InitialState()
    sensors: Sensors = Sensors()
    clock: Clock = Clock()
    watchdog_timeout_s: PositiveFloat = Field(0.5, description="stale commands -> thrusters zero [s]")
    processes: Processes = Processes()
    open_loop: Optional[OpenLoop] = None
    autopilot: Optional[Autopilot] = None
    references: Optional[list[ReferenceStep]] = Field(None, min_length=1)
    mission: Optional[Mission] = Field(None, description="the mission the planner flies (processes.references: planner)")
    success: Optional[Success] = Field(None, description="pass/fail criteria of the run's metrics")

    @field_validator("seed")
    @classmethod
    def _seed_range(cls, seed: int) -> int:
        if not 0 <= seed <= INT64_MAX:
            raise ValueError(f"{seed} is outside the plant's range: expected an integer from 0 to {INT64_MAX} "
                             f"(2^63 - 1, the plant's seed being a signed 64-bit integer)")
        return seed

    @field_validator("duration_s")
    @classmethod
    def _duration_fits(cls, duration_s: float) -> float:
        if duration_s > MAX_DURATION_S:
            raise ValueError(f"{duration_s:g} s is more than the plant's clock can count: it keeps time in "
                             f"microseconds in a signed 64-bit integer, up to 2^63 - 1 us; expected at most "
                             f"{MAX_DURATION_S:g} s (and far less in practice: a run over a day needs --long-run)")
        return duration_s

    @model_validator(mode="after")
    def _consistent(self) -> "Scenario":
        if self.duration_s / self.clock.control_period_s > INT64_MAX:  # only with a period below 1 us
            raise FieldError("duration_s", f"{self.duration_s:g} s at clock.control_period_s "
                                           f"{self.clock.control_period_s:g} s is more control ticks than a signed "
                                           f"64-bit integer counts: expected at most {INT64_MAX} ticks")
        if self.processes.commander == "open_loop" and self.open_loop is None:
            raise FieldError("processes.commander", "is 'open_loop' but there is no 'open_loop' section")
        if self.processes.commander == "autopilot" and self.autopilot is None:
            raise FieldError("processes.commander", "is 'autopilot' but there is no 'autopilot' section")
        if self.processes.references == "scripted" and self.references is None:
            raise FieldError("processes.references", "is 'scripted' but there is no 'references' schedule")
        if self.references is not None and self.processes.references != "scripted":
            raise FieldError("references", f"this schedule is unused: processes.references is "
                                           f"'{self.processes.references}', and only 'scripted' plays it (set "
                                           f"processes.references: scripted, or remove the section)")
        if self.open_loop is not None and self.processes.commander != "open_loop":
            raise FieldError("open_loop", f"this section is unused: processes.commander is "
                                          f"'{self.processes.commander}', and only 'open_loop' plays its schedule "
                                          f"(set processes.commander: open_loop, or remove the section)")
        if self.processes.references == "scripted" and self.processes.commander not in ("autopilot", "external"):
            raise FieldError("processes.commander", f"processes.references 'scripted' needs processes.commander "
                                                    f"'autopilot' or 'external', not '{self.processes.commander}' "
                                                    f"(something must follow its references)")
        ticks = self.duration_s / self.clock.control_period_s
        if abs(ticks - round(ticks)) > 1e-6:  # the division's own error is ~1e-16 x ticks
            period, below = self.clock.control_period_s, math.floor(ticks)
            nearest = " or ".join(f"{k * period:.10g} s" for k in (below, below + 1) if k > 0)
            raise FieldError("duration_s", f"{self.duration_s:g} s is not a whole multiple of "
                                           f"clock.control_period_s ({period:g} s): the run ends on a control "
                                           f"tick, so it would be cut to {below * period:.10g} s; expected a "
                                           f"multiple, the nearest being {nearest}")
        if self.references is not None and self.autopilot is not None and self.processes.commander == "autopilot":
            speed = self.autopilot.dofs.surge_speed
            for i, step in enumerate(self.references):
                if step.mode == "surge_speed" and step.enable.surge and speed.kp == speed.ki == speed.kd == 0.0:
                    raise FieldError(f"references.{i}.mode", "surge_speed needs the surge speed loop's gains, "
                                                             "autopilot.dofs.surge_speed (kp [N/(m/s)], ki, kd): "
                                                             "without them it gives no thrust and the vehicle "
                                                             "never moves")
        if self.references is not None and self.autopilot is not None and self.processes.commander == "autopilot":
            self._check_measured()
        for name in Sensors.model_fields:
            sensor = getattr(self.sensors, name)
            if sensor.enabled and sensor.delay_s >= self.duration_s:
                raise FieldError(f"sensors.{name}.delay_s", f"{sensor.delay_s:g} s is not shorter than duration_s "
                                                            f"({self.duration_s:g} s): the sensor would never report "
                                                            f"in the run; expected a delay in seconds (table 6.3: "
                                                            f"0.25 s), or sensors.{name}.enabled: false for a "
                                                            f"vehicle without it")
        if self.processes.tick_on == "nav" and self.clock.mode != "realtime":
            raise FieldError("processes.tick_on", "'nav' needs clock.mode 'realtime' (lockstep ticks are the "
                                                  "plant's SIM_CLOCK, which the participants must answer)")
        if self.references is not None:
            ts = [r.t_s for r in self.references]
            for i, (a, b) in enumerate(zip(ts, ts[1:]), 1):
                if b <= a:
                    raise FieldError(f"references.{i}.t_s",
                                     f"times t_s must increase strictly ({b:g} s follows {a:g} s)")
        schedules = (("references", self.references or []),
                     ("open_loop.schedule", self.open_loop.schedule if self.open_loop is not None else []))
        for where, steps in schedules:
            for i, step in enumerate(steps):
                if step.t_s >= self.duration_s:
                    raise FieldError(f"{where}.{i}.t_s", f"{step.t_s:g} s is not before the end of the run "
                                                         f"(duration_s = {self.duration_s:g} s), so this entry "
                                                         f"would never take effect: remove it or lengthen duration_s")
        return self

    def _check_measured(self) -> None:
        """A scripted reference must not ask the autopilot to control a DOF (one with gains) whose
        sensor the vehicle does not have: it would never be controlled (FAULT_NAV_INVALID)."""
        from autopilot.core.guidance import MEASURED_WITH  # no numpy, no cycle with this module
        for i, step in enumerate(self.references or []):
            for loop in MODE_LOOPS.get(step.mode, ()):
                dof = "surge" if loop == "surge_speed" else loop
                g = getattr(self.autopilot.dofs, loop)
                if not getattr(step.enable, dof) or g.kp == g.ki == g.kd == 0.0:
                    continue
                for sensor in (name for bit, name in SENSOR_OF_BIT.items() if MEASURED_WITH[loop] & bit):
                    if not getattr(self.sensors, sensor).enabled:
                        raise FieldError(f"references.{i}.enable.{dof}",
                                         f"{dof} is to be controlled ({step.mode}, autopilot.dofs.{loop} has "
                                         f"gains), but sensors.{sensor}.enabled is false: the autopilot would "
                                         f"never measure it (FAULT_NAV_INVALID); enable the sensor, or set "
                                         f"references.{i}.enable.{dof}: false")

    @model_validator(mode="after")
    def _mission_consistent(self) -> "Scenario":
        m, refs = self.mission, self.processes.references
        if refs == "planner" and m is None:
            raise FieldError("processes.references", "is 'planner' but there is no 'mission' section")
        if m is not None and refs not in ("planner", "external"):
            raise FieldError("mission", f"a 'mission' section needs processes.references 'planner' (or 'external'), "
                                        f"not '{refs}'")
        if refs == "planner" and self.processes.commander not in ("autopilot", "external"):
            raise FieldError("processes.commander", "processes.references 'planner' needs processes.commander "
                                                    "'autopilot' or 'external' (something must follow its references)")
        # after the check that something follows the references, the more telling error
        if self.autopilot is not None and self.processes.commander in ("open_loop", "none"):
            raise FieldError("autopilot", f"this section is unused: processes.commander is "
                                          f"'{self.processes.commander}', and only 'autopilot' (or an 'external' "
                                          f"commander) reads it (set processes.commander: autopilot, or remove "
                                          f"the section)")
        if self.success is not None and self.success.mapping_cross_track_rms_max_m is not None and m is None:
            raise FieldError("success.mapping_cross_track_rms_max_m", "needs a 'mission' section")
        if self.success is not None and self.success.coverage_min is not None and m is None:
            raise FieldError("success.coverage_min", "needs a 'mission' section")
        if m is None:
            return self
        seabed = self.environment.seabed_depth_m
        depths = {"mission.transit.depth_m": m.transit.depth_m, "mission.surface_depth_m": m.surface_depth_m}
        if m.survey is not None and m.survey.depth_m is not None:
            depths["mission.survey.depth_m"] = m.survey.depth_m
        if m.camera.depth_m is not None:
            depths["mission.camera.depth_m"] = m.camera.depth_m
        for name, depth in depths.items():
            if depth >= seabed:
                raise FieldError(name, f"{depth:g} m must be above the seabed (environment.seabed_depth_m = "
                                       f"{seabed:g} m)")
        if m.camera.altitude_m is not None and m.camera.altitude_m > seabed:
            raise FieldError("mission.camera.altitude_m", f"{m.camera.altitude_m:g} m is above the surface: the "
                                                          f"seabed is at {seabed:g} m")
        start_n, start_e = self.initial_state.position_ned_m[:2]
        for i, poi in enumerate(m.pois):  # a known point the run cannot even reach
            distance_m = math.hypot(poi.position_ne_m[0] - start_n, poi.position_ne_m[1] - start_e)
            transit_s = distance_m / m.transit.speed_m_s
            if transit_s >= self.duration_s:
                raise FieldError(f"mission.pois.{i}.position_ne_m",
                                 f"({poi.position_ne_m[0]:g}, {poi.position_ne_m[1]:g}) m is "
                                 f"{distance_m:.4g} m from the start: the transit alone, at "
                                 f"mission.transit.speed_m_s = {m.transit.speed_m_s:g} m/s, takes {transit_s:.4g} s, "
                                 f"not less than duration_s = {self.duration_s:g} s; expected a point the run can "
                                 f"reach (or a longer duration_s)")
        # The sensors round to the nearest step, so the reading nearest a leg's end can be half a
        # step from it on each axis: res / 2 in depth and heading, res / sqrt(2) in the horizontal.
        tol = m.tolerances
        for name, tolerance, sensor, resolution, unit, axes in (
                ("position_m", tol.position_m, "position.resolution_m", self.sensors.position.resolution_m, "m", 2),
                ("depth_m", tol.depth_m, "depth.resolution_m", self.sensors.depth.resolution_m, "m", 1),
                ("heading_deg", tol.heading_deg, "heading.resolution_deg", self.sensors.heading.resolution_deg,
                 "deg", 1)):
            nearest = 0.5 * resolution * math.sqrt(axes)
            if tolerance < nearest:
                raise FieldError(f"mission.tolerances.{name}",
                                 f"{tolerance:g} {unit} is finer than the sensor can tell (sensors.{sensor} = "
                                 f"{resolution:g} {unit}): the measurement moves in {resolution:g} {unit} steps, so "
                                 f"the reading nearest the leg's end can be {nearest:.3g} {unit} from it and the end "
                                 f"may never read as reached; expected at least {nearest:.3g} {unit}")
        c = m.camera
        altitude = c.altitude_m if c.altitude_m is not None else seabed - c.depth_m
        if c.max_altitude_m is not None and c.max_altitude_m < altitude:
            raise FieldError("mission.camera.max_altitude_m", f"must be >= the mapping altitude ({altitude:g} m)")
        self._check_coverage_grid(altitude)
        return self

    def _check_coverage_grid(self, altitude_m: float) -> None:
        """The coverage raster of each POI's rectangle (mission_planner.core.CoverageGrid, which the
        planner fills live and the metrics from the true trajectory) must have at most
        MAX_COVERAGE_CELLS cells."""
        m = self.mission
        c, rect = m.camera, m.rectangle
        if c.cell_size_m is not None:
            size, field = c.cell_size_m, "mission.camera.cell_size_m"
            what = f"{size:g} m cells make"
        else:  # the default: a tenth of the footprint's smaller side at the mapping altitude
            along = 2.0 * altitude_m * math.tan(math.radians(c.fov_along_deg) / 2.0)
            across = 2.0 * altitude_m * math.tan(math.radians(c.fov_across_deg) / 2.0)
            size, field = min(along, across) / 10.0, "mission.rectangle"
            what = f"the default cell (a tenth of the camera footprint's smaller side, {size:.3g} m) makes"
        cells = coverage_cells(rect.length_m, rect.width_m, size)
        if cells <= MAX_COVERAGE_CELLS:
            return
        smallest = math.sqrt(rect.length_m * rect.width_m / MAX_COVERAGE_CELLS)
        while True:  # up to 3 digits, and up again while the cells, whole in each direction, are too many
            shown = float(f"{smallest:.3g}")
            shown = shown if shown >= smallest else float(f"{smallest * 1.001:.3g}")
            if coverage_cells(rect.length_m, rect.width_m, shown) <= MAX_COVERAGE_CELLS:
                break
            smallest = shown * 1.001
        raise FieldError(field, f"{what} {cells} cells of the {rect.length_m:g} x {rect.width_m:g} m rectangle "
                                f"(mission.rectangle), too many to count the coverage in time (the metrics take "
                                f"about 8 us a cell for a pass of the rectangle, the planner's step grows with "
                                f"it); expected at most {MAX_COVERAGE_CELLS} cells: a cell_size_m of at least "
                                f"{shown:g} m for this rectangle")


# ------------------------------------------------------------------------------- resolution

class ScenarioError(Exception):
    """Bad input: the message names the file, the field path and what was expected."""


class _PathError(Exception):
    def __init__(self, prefix: str, error: ValidationError):
        super().__init__(prefix)
        self.prefix = prefix
        self.error = error


def _allowed_keys(model: type[BaseModel], loc: tuple) -> Optional[list[str]]:
    """The keys a section at `loc` (field names, list indices, dict keys) inside `model` allows,
    or None if that place is not a section of fixed keys."""
    t: object = model
    for part in loc:
        while True:  # unwrap Optional[...], Annotated[...]
            origin = typing.get_origin(t)
            if origin is Annotated:
                t = typing.get_args(t)[0]
            elif origin in (typing.Union, types.UnionType):
                t = next((a for a in typing.get_args(t) if a is not type(None)), None)
            else:
                break
        if isinstance(t, type) and issubclass(t, BaseModel):
            if part not in t.model_fields:
                return None
            t = t.model_fields[part].annotation
        elif typing.get_origin(t) in (list, tuple) and isinstance(part, int):
            t = typing.get_args(t)[0]
        elif typing.get_origin(t) is dict:
            t = typing.get_args(t)[1]
        else:
            return None
    while typing.get_origin(t) in (Annotated, typing.Union, types.UnionType):
        t = next(a for a in typing.get_args(t) if a is not type(None))
    return list(t.model_fields) if isinstance(t, type) and issubclass(t, BaseModel) else None


def _unknown_key(key: object, allowed: Optional[list[str]]) -> str:
    """The message of an unknown key: the closest allowed keys, and all of them when few."""
    msg = "unknown key (not in the schema; check the spelling)"
    if not allowed:
        return msg
    close = difflib.get_close_matches(str(key), allowed, n=3, cutoff=0.6)
    if close:
        msg += "; did you mean " + " or ".join(f"'{k}'" for k in close) + "?"
    if len(allowed) <= 12:
        msg += f" (allowed here: {', '.join(allowed)})"
    return msg


def _in_overrides(overrides: dict, path: str) -> bool:
    """Whether a vehicle field path ("inertia_kgm2.yaw", "thrusters.aft.lag.type") is set by
    `vehicle.overrides`: its keys lead to it, or to a value that replaces the part holding it."""
    node: object = overrides
    for part in path.split("."):
        if not isinstance(node, dict):
            return True  # the overrides give a whole value (a list, a number) that holds this field
        if part not in node:
            return False
        node = node[part]
    return True


def _format(file: Path, error: ValidationError, prefix: str = "", model: type[BaseModel] | None = None,
            overrides: tuple[Path, dict] | None = None) -> str:
    """One line per error: file, field path, what was expected. A model validator's FieldError
    adds its field to the path; pydantic's "Value error, " prefix is dropped. With `overrides`
    (the scenario file and its vehicle.overrides), an error in a field the overrides set names the
    scenario file and the path vehicle.overrides.<field>, and the vehicle file they apply to."""
    lines = []
    for e in error.errors():
        loc = ".".join(str(p) for p in e["loc"] if p not in ("function-after",))
        cause = (e.get("ctx") or {}).get("error")
        msg = str(cause) if e["type"] in ("value_error", "assertion_error") and cause is not None else e["msg"]
        if isinstance(cause, FieldError):
            loc = ".".join(p for p in (loc, cause.path) if p)
        path = ".".join(p for p in (prefix, loc) if p)
        if not path:  # a check across sections that names its field first ("processes.tick_on: ...")
            named = re.match(r"([a-z_]+(?:\.[a-z0-9_]+)*)(:?) ", msg)
            if named and named.group(1).split(".")[0] in (model or Scenario).model_fields:
                path, msg = named.group(1), msg[named.end():] if named.group(2) else msg
            else:
                path = "(top level)"
        if e["type"] == "extra_forbidden":
            raw_loc = tuple(p for p in e["loc"] if p != "function-after")
            base = Thruster if prefix.startswith("thrusters.") else (model or Scenario)
            msg = _unknown_key(raw_loc[-1] if raw_loc else "", _allowed_keys(base, raw_loc[:-1]))
        elif e["type"] == "missing":
            msg = "missing required field"
        elif e["type"] == "finite_number":
            msg = "expected a finite number (.inf and .nan are not allowed)"
        got = f" (got {e['input']!r})" if e["type"] not in ("missing", "extra_forbidden") and \
            not isinstance(e.get("input"), dict) else ""
        if overrides is not None and overrides[1] and _in_overrides(overrides[1], path):
            lines.append(f"{overrides[0]}: field 'vehicle.overrides.{path}': {msg}{got} (merged over the vehicle "
                         f"file {file})")
        elif overrides is not None and overrides[1]:
            lines.append(f"{file} (with vehicle.overrides of {overrides[0]}): field '{path}': {msg}{got}")
        elif overrides is not None:
            lines.append(f"{file} (vehicle.file of {overrides[0]}): field '{path}': {msg}{got}")
        else:
            lines.append(f"{file}: field '{path}': {msg}{got}")
    return "\n".join(lines)


class _UniqueKeyLoader(yaml.SafeLoader):
    """SafeLoader that rejects a key given twice in one mapping (plain YAML keeps the last one)."""

    def flatten_mapping(self, node):
        # Checked once per node, before merge keys (<<) are expanded into it: a key a merge
        # brings in may be overridden, a key written twice may not.
        checked = self.__dict__.setdefault("_checked", set())
        if id(node) not in checked:
            checked.add(id(node))
            seen: dict = {}
            for key_node, _ in node.value:
                if key_node.tag == "tag:yaml.org,2002:merge" or not isinstance(key_node, yaml.ScalarNode):
                    continue
                key = self.construct_object(key_node)
                first = seen.setdefault(key, key_node)
                if first is not key_node:
                    raise _DuplicateKey(key, first.start_mark.line + 1, key_node.start_mark.line + 1)
        super().flatten_mapping(node)


# YAML 1.1 (PyYAML) reads a number with an exponent but no point (1e-3) or no sign in the
# exponent (2.5e1) as text; YAML 1.2 and every user read it as a number. The scenario loader
# (and --set values) take it as one.
_UniqueKeyLoader.add_implicit_resolver(
    "tag:yaml.org,2002:float", re.compile(r"^[-+]?(?:[0-9][0-9_]*(?:\.[0-9_]*)?|\.[0-9_]+)[eE][-+]?[0-9]+$"),
    list("-+0123456789."))


def yaml_value(text: str):
    """One value as scenario files read it (a --set value): YAML, numbers like 1e-3 included."""
    return yaml.load(text, Loader=_UniqueKeyLoader)


class _DuplicateKey(Exception):
    def __init__(self, key, first_line: int, line: int):
        super().__init__(key)
        self.key, self.first_line, self.line = key, first_line, line


# Limits of what a scenario or vehicle file may be. The shipped files are 2-6 KB: 1 MiB is far
# above any real one and still read and parsed in about a second (PyYAML reads some 0.7 MB/s).
MAX_FILE_BYTES = 1 << 20
# Mappings and lists inside each other: the deepest shipped field is 6 levels down
# (vehicle.overrides.thrusters.<name>.lag.type). The composer recurses per level, and Python's
# recursion limit (1000 frames) gave a RecursionError at 494 levels of flow lists.
MAX_NESTING = 50
# Nodes that aliases may add to a file when expanded. An anchor reused a few times (a thruster
# model's fields) adds tens of nodes; "billion laughs" (9 levels of 9 aliases) adds 387 million,
# which every later step (merging the overrides, validation, an error's repr) would expand.
MAX_ALIAS_NODES = 10_000


class _Refused(Exception):
    """A file the loader stops reading: `mark` is where (or None), `message` what was expected."""

    def __init__(self, message: str, mark=None):
        super().__init__(message)
        self.message, self.mark = message, mark


class _BoundedLoader(_UniqueKeyLoader):
    """Counts while it composes: the nesting depth, and the nodes every alias stands for (the size
    of its anchor's subtree); refuses past MAX_NESTING or MAX_ALIAS_NODES before anything expands."""

    def __init__(self, stream):
        super().__init__(stream)
        self._depth = 0
        self._alias_nodes = 0
        self._size: dict[int, int] = {}  # id(node) -> nodes in its expanded subtree
        self._open: list[int] = []       # the nodes being composed (innermost last): children's sizes

    def compose_node(self, parent, index):
        if self.check_event(yaml.AliasEvent):
            event = self.peek_event()
            node = super().compose_node(parent, index)
            size = self._size.get(id(node))
            if size is None:
                raise _Refused(f"alias '*{event.anchor}' refers to the list or mapping it is in (a structure that "
                               f"holds itself): expected a tree of values", event.start_mark)
            self._alias_nodes += size
            if self._alias_nodes > MAX_ALIAS_NODES:
                raise _Refused(f"aliases expand to more than {MAX_ALIAS_NODES} nodes (at '*{event.anchor}', "
                               f"{self._alias_nodes} so far; nested aliases, \"billion laughs\", expand "
                               f"exponentially): expected at most {MAX_ALIAS_NODES} nodes added by aliases",
                               event.start_mark)
            if self._open:
                self._open[-1] += size
            return node
        container = self.check_event(yaml.SequenceStartEvent, yaml.MappingStartEvent)
        self._depth += container
        if self._depth > MAX_NESTING:
            raise _Refused(f"nested deeper than {MAX_NESTING} levels of mappings and lists: expected at most "
                           f"{MAX_NESTING} (a scenario needs fewer than 10)", self.peek_event().start_mark)
        self._open.append(0)
        try:
            node = super().compose_node(parent, index)
        finally:
            self._depth -= container
            children = self._open.pop()
        size = 1 + children
        self._size[id(node)] = size
        if self._open:
            self._open[-1] += size
        return node


def _file_kind(mode: int) -> str:
    for test, kind in ((stat.S_ISDIR, "a folder"), (stat.S_ISFIFO, "a FIFO (named pipe)"),
                       (stat.S_ISCHR, "a character device"), (stat.S_ISBLK, "a block device"),
                       (stat.S_ISSOCK, "a socket")):
        if test(mode):
            return kind
    return "not a regular file"


def _read_bytes(path: Path) -> bytes:
    """The bytes of a regular file of at most MAX_FILE_BYTES; `_Refused` otherwise, before it reads
    anything it should not: a folder, a FIFO (opening one for reading blocks until a writer comes),
    a device (/dev/zero never ends), a file over the limit (refused by its size)."""
    def refuse_kind(mode: int) -> None:
        kind = _file_kind(mode)
        if kind == "a folder":
            raise _Refused("is a folder, not a file: expected a YAML file")
        raise _Refused(f"is {kind}, not a regular file: expected a YAML file")

    try:
        st = os.stat(path)
    except OSError as e:
        raise _Refused(f"cannot read: {e.strerror}") from None
    if not stat.S_ISREG(st.st_mode):
        refuse_kind(st.st_mode)
    try:  # O_NONBLOCK: should the path have become a FIFO since the stat, the open does not block
        fd = os.open(path, os.O_RDONLY | os.O_NONBLOCK | os.O_NOCTTY | os.O_CLOEXEC)
    except OSError as e:
        raise _Refused(f"cannot read: {e.strerror}") from None
    try:
        st = os.fstat(fd)
        if not stat.S_ISREG(st.st_mode):
            refuse_kind(st.st_mode)
        too_big = (f"bytes is more than the 1 MiB ({MAX_FILE_BYTES} bytes) a scenario or vehicle file may have "
                   f"(the shipped ones have a few KB): expected a file of at most 1 MiB")
        if st.st_size > MAX_FILE_BYTES:
            raise _Refused(f"{st.st_size} {too_big}")
        chunks, size = [], 0
        while size <= MAX_FILE_BYTES:  # a file growing while read is cut at the limit, not read on
            chunk = os.read(fd, MAX_FILE_BYTES + 1 - size)
            if not chunk:
                break
            chunks.append(chunk)
            size += len(chunk)
        if size > MAX_FILE_BYTES:
            raise _Refused(f"more than {MAX_FILE_BYTES} {too_big}")
        return b"".join(chunks)
    except OSError as e:
        raise _Refused(f"cannot read: {e.strerror}") from None
    finally:
        os.close(fd)


def _parse_yaml(path: Path) -> dict:
    """A YAML file as a mapping; `_Refused` (with the position where there is one) if it cannot
    be read, is not UTF-8, not valid YAML, over a limit, not a mapping, or holds a key twice."""
    data = _read_bytes(path)
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as e:
        raise _Refused(f"not UTF-8 text (byte 0x{data[e.start]:02x} at offset {e.start}): expected a YAML file in "
                       f"UTF-8") from None
    try:
        loader = _BoundedLoader(text)  # the reader checks the characters here: a NUL raises at once
    except yaml.reader.ReaderError as e:
        line = text.count("\n", 0, e.position) + 1
        column = e.position - (text.rfind("\n", 0, e.position) + 1) + 1
        name = " (NUL)" if e.character == 0 else ""
        raise _Refused(f"line {line}, column {column}: character 0x{e.character:02x}{name} is not allowed in a "
                       f"YAML file: expected printable UTF-8 text (a NUL byte: a binary file, or one cut short "
                       f"by a crash?)" if e.character == 0 else
                       f"line {line}, column {column}: character 0x{e.character:02x} is not allowed in a YAML "
                       f"file: expected printable UTF-8 text (control characters other than tab and newline "
                       f"may not appear, quoted or not; write them as \\x escapes in double quotes)") from None
    loader.name = str(path)  # the marks of its errors name the file, not "<unicode string>"
    try:
        data = loader.get_single_data()
    except _Refused as e:
        if e.mark is not None:
            raise _Refused(f"line {e.mark.line + 1}, column {e.mark.column + 1}: {e.message}") from None
        raise
    except _DuplicateKey as e:
        raise _Refused(f"line {e.line}: key '{e.key}' is given twice in one mapping (first on line "
                       f"{e.first_line}); each key may appear once") from None
    except yaml.MarkedYAMLError as e:
        mark = e.problem_mark or e.context_mark
        where = f"line {mark.line + 1}, column {mark.column + 1}: " if mark is not None else ""
        context = f" ({e.context} on line {e.context_mark.line + 1})" if e.context and e.context_mark else ""
        raise _Refused(f"{where}not valid YAML: {e.problem or e.context}{context}") from None
    except yaml.YAMLError as e:
        raise _Refused(f"not valid YAML: {e}") from None
    except RecursionError:  # the nesting limit is far below the recursion limit: not expected
        raise _Refused(f"nested too deep to read: expected at most {MAX_NESTING} levels of mappings and "
                       f"lists") from None
    finally:
        loader.dispose()
    if data is None:
        raise _Refused("the file is empty (or holds only comments): expected a mapping of fields at the top level")
    if not isinstance(data, dict):
        raise _Refused(f"expected a mapping of fields at the top level, not {_yaml_kind(data)}")
    return data


def _yaml_kind(value) -> str:
    if isinstance(value, list):
        return "a list"
    if isinstance(value, str):
        return "a text"
    return f"a single value ({value!r})"


def read_yaml(path: Path) -> dict:
    """A YAML file as a mapping; ScenarioError (naming the file, and the line and column where there
    is one) if unreadable, not a regular file, over MAX_FILE_BYTES, not UTF-8, invalid YAML, nested
    deeper than MAX_NESTING, expanding aliases beyond MAX_ALIAS_NODES, not a mapping, or holding a
    key twice."""
    try:
        return _parse_yaml(Path(path))
    except _Refused as e:
        raise ScenarioError(f"{path}: {e.message}") from None


def deep_merge(base: dict, over: dict) -> dict:
    out = dict(base)
    for k, v in over.items():
        out[k] = deep_merge(out[k], v) if isinstance(v, dict) and isinstance(out.get(k), dict) else v
    return out


class ResolvedScenario(BaseModel):
    model_config = ConfigDict(arbitrary_types_allowed=True, frozen=True)
    path: Path
    scenario: Scenario
    vehicle_path: Path
    vehicle: Vehicle
    thrusters: list[Thruster]

    def plant_config(self) -> dict:
        """The resolved plant config (JSON) the plant reads: SI units, thruster models merged."""
        s, v = self.scenario, self.vehicle
        vehicle = v.model_dump(mode="json", exclude={"thruster_models", "thrusters", "description"})
        vehicle["thrusters"] = [t.as_plant_dict() for t in self.thrusters]
        return {
            "vehicle": vehicle,
            "environment": s.environment.model_dump(mode="json"),
            "initial_state": {
                "position_ned_m": list(s.initial_state.position_ned_m),
                "rpy_rad": [math.radians(a) for a in s.initial_state.rpy_deg],
                "velocity_body_m_s": list(s.initial_state.velocity_body_m_s),
                "angular_velocity_body_rad_s": list(s.initial_state.angular_velocity_body_rad_s),
            },
            "sensors": {name: getattr(s.sensors, name).si() for name in Sensors.model_fields},
            "physics": {"timestep_s": s.clock.physics_timestep_s, "integrator": s.clock.integrator},
            "clock": {"mode": s.clock.mode, "control_period_s": s.clock.control_period_s,
                      "realtime_factor": s.clock.realtime_factor, "ack_timeout_s": s.clock.ack_timeout_s,
                      "keep_cpu_awake": s.clock.keep_cpu_awake},
            "duration_s": s.duration_s,
            "watchdog_timeout_s": s.watchdog_timeout_s,
            "seed": s.seed,
        }


# What each autopilot DOF needs from at least one thruster: its row of the allocation's
# configuration matrix [X Y Z K M N] (autopilot.core.allocation.configuration_matrix) not zero.
_ACTUATION = {"surge": ("a force along body x (forward)", 0), "surge_speed": ("a force along body x (forward)", 0),
              "sway": ("a force along body y (starboard)", 1), "heave": ("a force along body z (down)", 2),
              "yaw": ("a moment about body z", 5)}


def _check_actuated(path: Path, vehicle_path: Path, autopilot: Autopilot, thrusters: list[Thruster]) -> None:
    """An autopilot DOF with non-zero gains needs a thruster that acts in that direction; the
    allocation weights name thrusters of the vehicle."""
    names = [t.name for t in thrusters]
    for name in autopilot.thruster_weights:
        if name not in names:
            raise ScenarioError(f"{path}: field 'autopilot.thruster_weights.{name}': the vehicle has no thruster "
                                f"'{name}'; expected one of: {', '.join(names)} ({vehicle_path})")
    from autopilot.core.allocation import configuration_matrix  # numpy only: no cycle with this module
    matrix = configuration_matrix(thrusters) if thrusters else np.zeros((6, 1))
    for dof, (what, axis) in _ACTUATION.items():
        g = getattr(autopilot.dofs, dof)
        if g.kp == 0.0 and g.ki == 0.0 and g.kd == 0.0:
            continue
        if not abs(matrix[axis]).max() > 1e-6:
            raise ScenarioError(f"{path}: field 'autopilot.dofs.{dof}': non-zero gains, but no thruster acts in "
                                f"that direction: {dof} needs {what}, and none of the vehicle's thrusters gives it "
                                f"({', '.join(t.name for t in thrusters)}; {vehicle_path}); set the {dof} gains to "
                                f"0 or add such a thruster to the vehicle")


def _check_hull_placement(path: Path, scenario: Scenario, vehicle: Vehicle) -> None:
    """The hull (auvsim.hull, at the initial attitude; level for references) must start in the
    water (its lowest point below the surface) and not inside the seabed (touching it is fine: it
    rests on it), and a reference must not ask for a depth the hull cannot reach, its lowest point
    in the seabed (the autopilot would push against the seabed for ever)."""
    seabed, hull = scenario.environment.seabed_depth_m, vehicle.hull
    s0 = scenario.initial_state
    # (field, position, attitude, the reference step it belongs to or None)
    places = [("initial_state.position_ned_m", s0.position_ned_m, [math.radians(a) for a in s0.rpy_deg], None)]
    for i, step in enumerate(scenario.references or []):
        if step.mode in ("hold_pose", "surge_speed"):
            places.append((f"references.{i}.pose_ned_m", step.pose_ned_m, (0.0, 0.0, 0.0), step))
        elif step.mode == "track_line":
            places += [(f"references.{i}.line_start_ned_m", step.line_start_ned_m, (0.0, 0.0, 0.0), step),
                       (f"references.{i}.line_end_ned_m", step.line_end_ned_m, (0.0, 0.0, 0.0), step)]
    if hull_bottom_depth_m(s0.position_ned_m, places[0][2], hull.length_m, hull.diameter_m) <= 0.0:
        raise ScenarioError(f"{path}: field 'initial_state.position_ned_m': at depth {s0.position_ned_m[2]:g} m "
                            f"the whole hull is above the surface (depth 0, positive down); expected a start in the "
                            f"water: for a level hull a depth greater than -{0.5 * hull.diameter_m:g} m")
    for field, position, rpy, step in places:
        if step is not None and step.enable.heave and position[2] < 0.0:
            raise ScenarioError(f"{path}: field '{field}': depth {position[2]:g} m is above the surface (depth 0, "
                                f"positive down): expected a depth of at least 0 m (the autopilot's heave control "
                                f"would push the hull out of the water for ever)")
        bottom = hull_bottom_depth_m(position, rpy, hull.length_m, hull.diameter_m)
        if bottom > seabed + 1e-9:
            raise ScenarioError(f"{path}: field '{field}': at depth {position[2]:g} m the hull reaches down to "
                                f"{bottom:g} m, into the seabed (environment.seabed_depth_m = {seabed:g} m; "
                                f"hull {hull.length_m:g} x {hull.diameter_m:g} m): expected a depth of at most "
                                f"{position[2] - (bottom - seabed):g} m, where the hull rests on the seabed")


def quadratic_drag(vehicle: Vehicle, dof: str, rho_kg_m3: float) -> float:
    """The quadratic damping coefficient of surge or sway the plant uses, tuner included [kg/m]:
    `quadratic`, or 0.5 rho A C_D from `drag_coefficient` with A the frontal area pi D^2 / 4
    (surge) or the lateral area L D (sway), as plant_mujoco's quadraticDragFromCd (eq. 2.29;
    a test holds the two to the plant's coefficients.json)."""
    d = getattr(vehicle.damping, dof)
    if d.drag_coefficient is not None:
        L, D = vehicle.hull.length_m, vehicle.hull.diameter_m
        area_m2 = math.pi * D * D / 4.0 if dof == "surge" else L * D
        return d.tuner * 0.5 * rho_kg_m3 * area_m2 * d.drag_coefficient
    return d.tuner * (d.quadratic or 0.0)


def top_speed_m_s(vehicle: Vehicle, thrusters: list[Thruster], dof: str, sign: float,
                  rho_kg_m3: float) -> tuple[float, float]:
    """(force [N], speed [m/s]): the most thrust every thruster together gives along body x
    (surge) or y (sway) in the direction of `sign` (+1 forward or to starboard, -1 back or to
    port), and the still-water speed at which the damping, linear u + quadratic u^2, takes all
    of it (inf without damping). An upper bound: each thruster is taken at its most in that
    direction, whatever else it has to do."""
    from autopilot.core.allocation import Thruster as AllocatorThruster  # numpy only: no cycle
    axis = 0 if dof == "surge" else 1
    force_n = 0.0
    for t in thrusters:
        low_n, high_n = AllocatorThruster.from_dict(t.as_plant_dict()).thrust_limits_n
        along = sign * t.direction_body[axis]
        force_n += max(high_n * along, low_n * along)
    linear, quadratic = getattr(vehicle.damping, dof).linear, quadratic_drag(vehicle, dof, rho_kg_m3)
    if force_n <= 0.0:
        return force_n, 0.0  # no thrust that way: it does not move so, drag or none
    if linear == 0.0 and quadratic == 0.0:
        return force_n, math.inf
    return force_n, 2.0 * force_n / (linear + math.sqrt(linear * linear + 4.0 * quadratic * force_n))


def _check_speeds(path: Path, scenario: Scenario, vehicle: Vehicle, thrusters: list[Thruster]) -> None:
    """A speed asked of the vehicle must not be beyond its top speed, plus the current (which at
    best carries it along): a surge-speed reference's and a tracked line's (its body-frame parts,
    the line against the held heading; a DOF the reference disables is not asked), a mission's
    transit and survey (flown by surge) and its lane speed (lanes and the steps between them are
    flown by surge and by sway, whichever the lane policy)."""
    rho = scenario.environment.water_density_kg_m3
    current_m_s = math.hypot(*scenario.environment.current_ned_m_s[:2])
    # (field, what, speed along body x, speed along body y); signed: + forward / starboard
    asked: list[tuple[str, str, float, float]] = []
    for i, step in enumerate(scenario.references or []):
        field = f"references.{i}.speed_m_s"
        surge, sway = float(step.enable.surge), float(step.enable.sway)
        if step.mode == "surge_speed":
            asked.append((field, "", surge * step.speed_m_s, 0.0))
        elif step.mode == "track_line" and step.heading_policy == "along_line":
            asked.append((field, "", surge * step.speed_m_s, 0.0))
        elif step.mode == "track_line":  # heading held: the line's direction in the body frame
            d_north = step.line_end_ned_m[0] - step.line_start_ned_m[0]
            d_east = step.line_end_ned_m[1] - step.line_start_ned_m[1]
            across = math.atan2(d_east, d_north) - math.radians(step.heading_deg)
            asked.append((field, f" (the line at {math.degrees(across) % 360.0:.4g} deg to the held heading)",
                          surge * step.speed_m_s * math.cos(across), sway * step.speed_m_s * math.sin(across)))
    m = scenario.mission
    if m is not None:
        asked.append(("mission.transit.speed_m_s", "", m.transit.speed_m_s, 0.0))
        if m.survey is not None and m.survey.speed_m_s is not None:
            asked.append(("mission.survey.speed_m_s", "", m.survey.speed_m_s, 0.0))
        asked += [("mission.lanes.speed_m_s", " (lanes or the steps between them flown by surge)",
                   m.lanes.speed_m_s, 0.0)]
        asked += [("mission.lanes.speed_m_s", " (lanes or the steps between them flown by sway)", 0.0,
                   side * m.lanes.speed_m_s) for side in (1.0, -1.0)]
    for field, what, along_x, along_y in asked:
        for dof, speed_m_s in (("surge", along_x), ("sway", along_y)):
            if abs(speed_m_s) <= current_m_s + 1e-9:
                continue
            sign = 1.0 if speed_m_s > 0.0 else -1.0
            force_n, top_m_s = top_speed_m_s(vehicle, thrusters, dof, sign, rho)
            if abs(speed_m_s) > top_m_s + current_m_s + 1e-9:
                direction = {("surge", 1.0): "forward", ("surge", -1.0): "astern", ("sway", 1.0): "to starboard",
                             ("sway", -1.0): "to port"}[(dof, sign)]
                current = (f" and the current (environment.current_ned_m_s) adds at most {current_m_s:g} m/s"
                           if current_m_s > 0.0 else "")
                raise ScenarioError(
                    f"{path}: field '{field}': {abs(speed_m_s):.4g} m/s {direction}{what} is beyond the vehicle's top "
                    f"speed in {dof}: its thrusters give at most {force_n:.4g} N {direction}, which the {dof} "
                    f"damping (linear {getattr(vehicle.damping, dof).linear:g} kg/s, quadratic "
                    f"{quadratic_drag(vehicle, dof, rho):.4g} kg/m) balances at {top_m_s:.3g} m/s in still "
                    f"water{current}; expected at most {top_m_s + current_m_s:.3g} m/s")


# Shipped vehicle files: `vehicle.file` may name one without a path (see vehicle_candidates).
SHIPPED_VEHICLES_DIR = Path(__file__).resolve().parents[1] / "vehicles"
VEHICLE_SUFFIXES = (".yaml", ".yml")


def shipped_vehicles() -> list[str]:
    """The names of the shipped vehicle files (vehicles/*.yaml without the suffix)."""
    return sorted(p.stem for p in SHIPPED_VEHICLES_DIR.glob("*.yaml"))


def vehicle_candidates(scenario_path: Path, value: str) -> list[Path]:
    """Where `vehicle.file: value` of the scenario at scenario_path is looked for, in order. A path
    (with a '/') is taken relative to the scenario file's folder (absolute as given): one place.
    A bare name is looked for next to the scenario first, then among the shipped vehicles
    (vehicles/), with '.yaml' added unless it ends in .yaml or .yml: `gavia_tested` and
    `gavia_tested.yaml` name vehicles/gavia_tested.yaml wherever the scenario is."""
    if "/" in value:
        return [scenario_path.parent / value]
    name = value if value.endswith(VEHICLE_SUFFIXES) else value + ".yaml"
    return [scenario_path.parent / name, SHIPPED_VEHICLES_DIR / name]


def find_vehicle_file(scenario_path: Path, value: str) -> Optional[Path]:
    """The first of vehicle_candidates that exists (None if none does): what load_scenario reads."""
    return next((p for p in vehicle_candidates(scenario_path, value) if os.path.lexists(p)), None)


def _read_vehicle_file(path: Path, value: str) -> tuple[Path, dict]:
    """(the vehicle file a scenario names, its mapping); ScenarioError naming the scenario, the field
    vehicle.file, the value and the resolved path. The file must exist, be a regular file (a FIFO
    would block the read, a device is no file) and be named *.yaml or *.yml (so that no path, a
    typo or a hostile scenario's, makes a run as root read a system file such as /etc/shadow): all
    checked by stat and name before the file is opened."""
    candidates = vehicle_candidates(path, value)
    found = find_vehicle_file(path, value)
    field = f"{path}: field 'vehicle.file': '{value}'"
    if found is None:
        if len(candidates) == 1:
            where = str(candidates[0].resolve())
        else:
            where = "looked for as " + ", then ".join(str(c) for c in candidates)
        names = shipped_vehicles()
        close = difflib.get_close_matches(Path(value).stem, names, n=1, cutoff=0.6)
        mean = f"; did you mean '{close[0]}'?" if close else ""
        example = "gavia_tested" if "gavia_tested" in names else (names[0] if names else "NAME")
        raise ScenarioError(f"{field} ({where}): no such file{mean}; expected a vehicle file: a path relative to "
                            f"the scenario file's folder, or the name of a shipped vehicle; the shipped vehicles "
                            f"({SHIPPED_VEHICLES_DIR}): {', '.join(names)} (name one without a path, e.g. "
                            f"vehicle.file: {example})")
    field = f"{field} ({found.resolve()})"
    try:
        mode = os.stat(found).st_mode
    except OSError as e:  # a dangling symlink, a folder on the way not searchable
        raise ScenarioError(f"{field}: cannot read: {e.strerror}") from None
    if stat.S_ISDIR(mode):
        raise ScenarioError(f"{field}: is a folder, not a vehicle file (expected one like vehicles/*.yaml)")
    if not stat.S_ISREG(mode):
        raise ScenarioError(f"{field}: is {_file_kind(mode)}, not a regular file: expected a vehicle file "
                            f"(vehicles/*.yaml)")
    if not found.name.endswith(VEHICLE_SUFFIXES):
        raise ScenarioError(f"{field}: not a vehicle file: expected a file named *.yaml or *.yml (like "
                            f"vehicles/*.yaml); the file was not read")
    try:
        data = _parse_yaml(found)
    except _Refused as e:
        raise ScenarioError(f"{field}: {e.message}") from None
    if not _vehicle_keys(data):
        raise ScenarioError(f"{field}: is a scenario, not a vehicle file (expected one like vehicles/*.yaml: hull, "
                            f"mass_kg, thrusters, ...)")
    return found, data


def load_scenario(path: str | Path) -> ResolvedScenario:
    """Reads and validates a scenario and its vehicle; raises ScenarioError on any bad input."""
    path = Path(path)
    raw = read_yaml(path)
    try:
        scenario = Scenario.model_validate(raw)
    except ValidationError as e:
        raise ScenarioError(_format(path, e)) from None

    vehicle_path, vfile = _read_vehicle_file(path, scenario.vehicle.file)
    over, known = scenario.vehicle.overrides.get("thrusters"), vfile.get("thrusters")
    if isinstance(over, dict) and isinstance(known, dict):
        for name in over:
            if name not in known:  # the overrides change the vehicle's thrusters, they do not add any
                raise ScenarioError(f"{path}: field 'vehicle.overrides.thrusters.{name}': unknown thruster; the "
                                    f"vehicle ({vehicle_path}) has {', '.join(map(str, known))}")
    vraw = deep_merge(vfile, scenario.vehicle.overrides)
    over = (path, scenario.vehicle.overrides)
    try:
        vehicle = Vehicle.model_validate(vraw, context={
            "water_density_kg_m3": scenario.environment.water_density_kg_m3})
        thrusters = vehicle.resolved_thrusters()
    except ValidationError as e:
        raise ScenarioError(_format(vehicle_path, e, model=Vehicle, overrides=over)) from None
    except _PathError as e:
        raise ScenarioError(_format(vehicle_path, e.error, e.prefix, overrides=over)) from None

    if scenario.autopilot is not None:
        _check_actuated(path, vehicle_path, scenario.autopilot, thrusters)
    _check_hull_placement(path, scenario, vehicle)
    _check_speeds(path, scenario, vehicle, thrusters)
    names = {t.name for t in thrusters}
    if scenario.open_loop is not None:
        for i, step in enumerate(scenario.open_loop.schedule):
            for n in step.commands:
                if n not in names:
                    raise ScenarioError(f"{path}: field 'open_loop.schedule.{i}.commands.{n}': unknown thruster; "
                                        f"expected one of {', '.join(sorted(names))}")
    return ResolvedScenario(path=path, scenario=scenario, vehicle_path=vehicle_path, vehicle=vehicle,
                            thrusters=thrusters)


def load_vehicle(path: str | Path) -> tuple[Vehicle, list[Thruster]]:
    """Reads and validates a vehicle file alone; raises ScenarioError on any bad input."""
    path = Path(path)
    try:
        vehicle = Vehicle.model_validate(read_yaml(path))
        return vehicle, vehicle.resolved_thrusters()
    except ValidationError as e:
        raise ScenarioError(_format(path, e, model=Vehicle)) from None
    except _PathError as e:
        raise ScenarioError(_format(path, e.error, e.prefix)) from None


def is_vehicle_file(path: str | Path) -> bool:
    """Whether a file's top-level keys fit a vehicle file better than a scenario (ties: a scenario)."""
    return _vehicle_keys(read_yaml(Path(path)))


def _vehicle_keys(data: dict) -> bool:
    """Whether a file's mapping has more of a vehicle file's top-level keys than of a scenario's."""
    keys = set(data)
    common = Vehicle.model_fields.keys() & Scenario.model_fields.keys()  # name, description
    return len(keys & (Vehicle.model_fields.keys() - common)) > len(keys & (Scenario.model_fields.keys() - common))


def json_schema() -> dict:
    """JSON Schema of scenario files, for editors."""
    return Scenario.model_json_schema()


# ------------------------------------------------------------------------------ run estimate

# Bytes a message takes in the bus log (LCM event log: a 28-byte event header, the channel name,
# the encoded message), measured on shipped runs of today's message types (lcmtypes/): the event
# sizes per channel in bus.lcmlog of open_loop_sway (3601 ticks), cs1_sway_100mm (6001) and
# poi_survey (21794 ticks), divided by the ticks. Every tick the plant publishes SIM_CLOCK (88 B),
# AUV_STATE (261 B), AUV_NAV (167 B) and AUV_THRUSTER_STATE; the commander AUV_THRUSTER_CMD; each
# lockstep participant one SIM_ACK (90 B, 1.05 a tick with the extra acks of the start and the end);
# the autopilot AUV_AUTOPILOT_STATUS (279 B on average, its fault text varies); the planner
# AUV_MISSION_STATUS (135 B) and an AUV_REFERENCE every 20 ticks or so (8 B a tick); scripted
# references 7 B a tick (their rare references and acks); heartbeats and the rest under 1 B a tick.
# The thruster messages grow with the thrusters and their names, so they are computed from the
# encoding: a string is a 4-byte length, the text and a NUL, a double 8 bytes. With these the
# estimate is within 0.4 % of the three logs (1178.0, 1464.0 and 1694.0 bytes a tick estimated
# against 1177.7, 1459.7 and 1688.0 in the logs). A mission that ends early (end_run) logs less.
_LOG_EVENT_HEADER_B = 28
_PLANT_TICK_B = 88 + 261 + 167       # SIM_CLOCK, AUV_STATE, AUV_NAV
_ACK_TICK_B = 94                     # a lockstep participant's SIM_ACK (90 B x 1.05)
_AUTOPILOT_STATUS_TICK_B = 279
_PLANNER_TICK_B = 135 + 8            # AUV_MISSION_STATUS, AUV_REFERENCE
_SCRIPTED_REFERENCES_TICK_B = 2      # AUV_REFERENCE (its acks are in _SCRIPTED_ACK_TICK_B)
_SCRIPTED_ACK_TICK_B = 5             # the references player acks only the ticks it publishes on
_OTHER_TICK_B = 1                    # heartbeats, probes, plans, detections

# Wall time a lockstep tick takes, measured here (2 shared cores, other work running): open loop
# 0.385 ms a tick (10 Hz, 20 physics steps), closed loop 0.83 ms (100 Hz, 2 steps), the demo
# mission 1.40 ms (20 Hz, 10 steps; 0.62 ms on an idle machine, see the README's mission table);
# a physics step with the hydrodynamics 11-14 us (plant_mujoco --bench). The range: at best the
# open loop's tick less its physics, 0.15 ms, plus 8 us a step; at worst the mission's under load
# with some margin, 1.5 ms, plus 20 us a step.
_LOCKSTEP_TICK_S = (0.15e-3, 1.5e-3)
_PHYSICS_STEP_S = (8e-6, 20e-6)

# When `auvsim validate` and `auvsim run` say what a run will take (a duration typed in ms, a run
# far longer than the shipped ones, at most 2400 s), and what `auvsim run` refuses without
# --long-run.
LONG_RUN_SIMULATED_S = 3600.0
LONG_RUN_LOG_BYTES = 1e9
CAP_SIMULATED_S = 86400.0
CAP_LOG_BYTES = 10e9


def _thruster_messages_bytes(names: list[str]) -> tuple[int, int]:
    """(AUV_THRUSTER_STATE, AUV_THRUSTER_CMD) event bytes in the log for these thrusters."""
    strings = sum(4 + len(n.encode()) + 1 for n in names)
    n = len(names)
    # fingerprint 8, utime 8, num_thrusters 4, names, 5 doubles each, energy_total 8, watchdog 1,
    # last_command_utime and 4 counters 8 each
    state = _LOG_EVENT_HEADER_B + len("AUV_THRUSTER_STATE") + 8 + 8 + 4 + strings + 5 * 8 * n + 8 + 1 + 5 * 8
    # fingerprint 8, utime, seq, run_id 8 each, num_thrusters 4, names, a double each
    command = _LOG_EVENT_HEADER_B + len("AUV_THRUSTER_CMD") + 8 + 3 * 8 + 4 + strings + 8 * n
    return state, command


class RunEstimate(BaseModel):
    """What a run will take: control ticks (t = 0 ... duration_s), bus log bytes, wall time range."""
    model_config = ConfigDict(frozen=True)
    ticks: int
    duration_s: float
    log_bytes: float
    wall_s: tuple[float, float]
    lockstep: bool

    @property
    def long(self) -> bool:
        """Worth a word before it starts (over an hour simulated or a GB of log)."""
        return self.duration_s > LONG_RUN_SIMULATED_S or self.log_bytes > LONG_RUN_LOG_BYTES


def _size(n: float) -> str:
    for unit, scale in (("TB", 1e12), ("GB", 1e9), ("MB", 1e6), ("kB", 1e3)):
        if n >= scale:
            return f"{n / scale:.2g} {unit}"
    return f"{n:.0f} B"


def _duration(seconds: float) -> str:
    for unit, scale in (("days", 86400.0), ("h", 3600.0), ("min", 60.0)):
        if seconds >= scale:
            return f"{seconds / scale:.2g} {unit}"
    return f"{seconds:.2g} s"


def estimate_run(resolved: "ResolvedScenario", live_recorder: bool = False) -> RunEstimate:
    """The ticks, the bus log size and the wall time a run of the scenario will take (pure: from
    the scenario alone; see the measurements above). `live_recorder`: the recorder acks every tick
    (`auvsim run --recorder live`)."""
    s = resolved.scenario
    period = s.clock.control_period_s
    ticks = int(round(s.duration_s / period)) + 1
    lockstep = s.clock.mode == "lockstep"
    state_b, command_b = _thruster_messages_bytes([t.name for t in resolved.thrusters])
    per_tick = _PLANT_TICK_B + state_b + _OTHER_TICK_B
    ack = _ACK_TICK_B if lockstep else 0
    if s.processes.commander != "none":
        per_tick += command_b + ack
    if s.processes.commander == "autopilot":
        per_tick += _AUTOPILOT_STATUS_TICK_B
    if s.processes.references == "planner":
        per_tick += _PLANNER_TICK_B + ack
    elif s.processes.references == "scripted":
        per_tick += _SCRIPTED_REFERENCES_TICK_B + (_SCRIPTED_ACK_TICK_B if lockstep else 0)
    if live_recorder:
        per_tick += ack
    if lockstep:
        steps = round(period / s.clock.physics_timestep_s)
        wall = tuple(ticks * (tick + steps * step) for tick, step in zip(_LOCKSTEP_TICK_S, _PHYSICS_STEP_S))
    else:
        wall = (s.duration_s / s.clock.realtime_factor,) * 2
    return RunEstimate(ticks=ticks, duration_s=s.duration_s, log_bytes=float(ticks * per_tick), wall_s=wall,
                       lockstep=lockstep)


def describe_run(resolved: "ResolvedScenario", estimate: RunEstimate) -> str:
    """One line on what a run will take: ticks, log size, wall time."""
    s = resolved.scenario
    lo, hi = estimate.wall_s
    wall = (f"{_duration(lo)} to {_duration(hi)} of wall time (lockstep, as fast as the processes answer)"
            if estimate.lockstep else f"{_duration(lo)} of wall time (real time x {s.clock.realtime_factor:g})")
    return (f"{resolved.path}: a long run: {estimate.ticks} ticks ({s.duration_s:g} s at clock.control_period_s "
            f"{s.clock.control_period_s:g} s), a bus log of about {_size(estimate.log_bytes)}, {wall}; is "
            f"duration_s in seconds?")


def run_size_problem(resolved: "ResolvedScenario", estimate: RunEstimate, free_bytes: Optional[int],
                     where: Path, long_run: bool) -> Optional[str]:
    """Why `auvsim run` refuses the run before it starts, or None: its log would not fit in the
    free_bytes where the run folder goes (`where`; --long-run or not), or it is beyond the cap
    (CAP_SIMULATED_S, CAP_LOG_BYTES) and long_run is not given."""
    d = resolved.scenario.duration_s
    field = f"{resolved.path}: field 'duration_s'"
    if free_bytes is not None and estimate.log_bytes > free_bytes:
        return (f"{field}: {d:g} s makes a bus log of about {_size(estimate.log_bytes)}, more than the "
                f"{_size(free_bytes)} free where the run folder would be ({where}); expected a shorter run, or "
                f"--runs-dir on a file system with room for it")
    if not long_run and (d > CAP_SIMULATED_S or estimate.log_bytes > CAP_LOG_BYTES):
        return (f"{field}: {d:g} s is more than a run may take without --long-run (a simulated day, "
                f"{CAP_SIMULATED_S:g} s, or {_size(CAP_LOG_BYTES)} of bus log): this one would be "
                f"{estimate.ticks} ticks, about {_size(estimate.log_bytes)} of log and "
                f"{_duration(estimate.wall_s[0])} or more of wall time; give --long-run to run it anyway")
    return None


def free_bytes_at(path: Path) -> tuple[Optional[int], Path]:
    """(bytes free to the user on the file system path is or would be on, the folder asked): the
    nearest existing folder of path."""
    import shutil
    folder = Path(path).absolute()
    while not folder.exists() and folder != folder.parent:
        folder = folder.parent
    try:
        return shutil.disk_usage(folder).free, folder
    except OSError:
        return None, folder
