"""The vehicle file (vehicles/*.yaml, or a scenario's vehicle.overrides over it): hull, mass and
inertia, buoyancy, added mass, damping, thruster models and sites. Body frame FRD, origin at the
CG; SI units (the unit is in each field's name or description)."""
from __future__ import annotations

import math
from typing import Annotated, Literal, Optional

from pydantic import (Field, NonNegativeFloat, PositiveFloat, PrivateAttr, ValidationError, ValidationInfo,
                      field_validator, model_validator)

from auvsim.hull import cylinder_volume_m3, hull_volume_m3
from auvsim.schema.base import FieldError, Strict, Vec3, _PathError
from auvsim.schema.environment import Environment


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
    surge: NonNegativeFloat = Field(0.0, description="-X_udot: added mass in surge [kg]")
    sway: NonNegativeFloat = Field(0.0, description="-Y_vdot: added mass in sway [kg]")
    heave: NonNegativeFloat = Field(0.0, description="-Z_wdot: added mass in heave [kg]")
    roll: NonNegativeFloat = Field(0.0, description="-K_pdot: added moment of inertia in roll [kg m^2]")
    pitch: NonNegativeFloat = Field(0.0, description="-M_qdot: added moment of inertia in pitch [kg m^2]")
    yaw: NonNegativeFloat = Field(0.0, description="-N_rdot: added moment of inertia in yaw [kg m^2]")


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
    surge: DampingDof = Field(description="X_u [kg/s], X_u|u| [kg/m]")
    sway: DampingDof = Field(description="Y_v [kg/s], Y_v|v| [kg/m]")
    heave: DampingDof = Field(description="Z_w [kg/s], Z_w|w| [kg/m]")
    roll: DampingDof = Field(description="K_p [kg m^2/s], K_p|p| [kg m^2]")
    pitch: DampingDof = Field(description="M_q [kg m^2/s], M_q|q| [kg m^2]")
    yaw: DampingDof = Field(description="N_r [kg m^2/s], N_r|r| [kg m^2]")
    surface_heave_damping_ratio: NonNegativeFloat = Field(
        1.0, description="surface (wave-making) heave damping while the hull pierces the surface, as the fraction "
                         "of critical damping of its heave mode at the waterline, 2 sqrt(rho g A_wp (m + Z_w')) "
                         "[-]; 0: none (docs/physics.md, Buoyancy and the surface)")


class Lag(Strict):
    type: Literal["none", "first_order", "second_order"] = Field(
        description="the thrust's dynamics towards the static thrust of the command: none (instantaneous), "
                    "first_order 1/(T s + 1), second_order omega_n^2 / (s^2 + 2 zeta omega_n s + omega_n^2) "
                    "(thesis table 5.2)")
    time_constant_s: Optional[PositiveFloat] = Field(None, description="first_order: time constant T [s]")
    omega_n_rad_s: Optional[PositiveFloat] = Field(
        None, description="second_order: natural frequency omega_n [rad/s]")
    zeta: Optional[PositiveFloat] = Field(None, description="second_order: relative damping zeta [-]")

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
    curve: Optional[Literal["linear", "quadratic", "table"]] = Field(
        None, description="static thrust of the effective command c: linear (T_max c), quadratic (T_max c|c|, the "
                          "propeller law) or table (interpolated table_points)")
    forward_max_n: Optional[PositiveFloat] = Field(None, description="thrust at command +1 [N]")
    backward_max_n: Optional[PositiveFloat] = Field(None, description="thrust magnitude at command -1 [N]")
    table_points: Optional[list[tuple[float, float]]] = Field(None, description="[command, thrust N] pairs")
    dead_band: Optional[Annotated[float, Field(ge=0.0, lt=1.0)]] = Field(
        None, description="commands with |c| at most this give no thrust; above it the command is rescaled to (|c| "
                          "- dead_band) / (1 - dead_band) [-], 0 to < 1")
    max_thrust_n: Optional[NonNegativeFloat] = Field(
        None, description="saturation of the thrust magnitude [N]; 0: none (the curve's own ends)")
    lag: Optional[Lag] = Field(None, description="the thrust's dynamics (default: none)")
    rated_thrust_n: Optional[PositiveFloat] = Field(
        None, description="thrust at which the thruster draws rated_power_w [N]; the autopilot's allocation limits "
                          "use it")
    rated_power_w: Optional[NonNegativeFloat] = Field(
        None, description="electrical power at rated_thrust_n [W]; the plant models P = P_rated |T / T_rated|^1.5 "
                          "(energy in the metrics); 0: not modelled")
    max_rpm: Optional[NonNegativeFloat] = Field(
        None, description="shaft speed at effective command 1 [rpm] (reported in AUV_THRUSTER_STATE); 0: not "
                          "modelled")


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
# A vehicle file alone is checked under the scenario's default gravity (environment.gravity_m_s2).
STANDARD_GRAVITY_M_S2 = Environment.model_fields["gravity_m_s2"].default
THRUSTER_MARGIN_M = 0.5  # how far outside the hull (brackets, a stern propeller) a thruster may sit


class Vehicle(Strict):
    name: str = Field(description="the vehicle's name (shown in auvsim validate and the recording)")
    description: str = Field("", description="free text: what vehicle, after which source")
    hull: Hull = Field(
        description="the hull's size: an ellipsoid of revolution L x D for buoyancy, added mass and the seabed "
                    "contact")
    mass_kg: PositiveFloat = Field(
        description="dry mass m [kg], between a tenth of the water the hull's ellipsoid displaces and twice its "
                    "cylinder's (thesis table 5.3: 63 kg for the tested Gavia)")
    inertia_kgm2: Inertia = Field(description="principal moments of inertia about the CG in body axes [kg m^2]")
    centre_of_buoyancy_body_m: Vec3 = Field(description="CB relative to CG, body FRD [m] (negative z: above)")
    net_buoyancy_n: float = Field(
        description="B - W when fully submerged [N]; > 0 floats. Between -m g (B = 0) and rho g pi/4 L D^2 - m g "
                    "(B at most the water of the cylinder L x D around the hull), in the scenario's water and "
                    "gravity (a vehicle file alone: fresh water, 9.81 m/s^2)")
    added_mass: AddedMass = Field(description="added-mass model (thesis sec. 2.4)")
    damping: Damping = Field(description="linear and quadratic damping per DOF (thesis eq. 2.22, sec. 3.4.4)")
    thruster_models: dict[str, ThrusterFields] = Field(
        {}, description="named thruster models (curve, limits, lag, power) the sites in 'thrusters' refer to by "
                        "'model'")
    thrusters: dict[str, ThrusterSite] = Field(
        description="thruster sites by name: position, direction, and a model or fields of their own (a site's "
                    "field wins over its model's); at least one")

    # The validation context the vehicle was checked with (the scenario's water and gravity).
    _checked_in: Optional[dict] = PrivateAttr(None)

    @model_validator(mode="after")
    def _consistent(self, info: ValidationInfo) -> "Vehicle":
        # A model that holds a vehicle (ResolvedScenario) runs this validator again, without the
        # context: the vehicle is checked again in the water it was first checked in, not in fresh water.
        context = info.context if info.context is not None else self._checked_in
        if context is not None:
            self._checked_in = dict(context)
        context = context or {}
        self._check_mass(context.get("water_density_kg_m3"))
        self._check_net_buoyancy(context.get("water_density_kg_m3"), context.get("gravity_m_s2"))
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

    def _check_net_buoyancy(self, rho: Optional[float], g: Optional[float]) -> None:
        """The plant's buoyancy fully submerged is B = W + net_buoyancy_n, and a buoyancy is rho g V
        with V the water the hull displaces: V >= 0 gives B - W >= -m g, and a hull L x D
        displaces at most its circumscribed cylinder's water, so B - W <= rho g pi/4 L D^2 - m g.
        (Not the ellipsoid's pi/6 L D^2 that the plant's wet fraction and added mass take: real
        hulls are fuller; the shipped Gavia, 63 kg on 2.3 x 0.2 m, is neutral with 1.3 times the
        ellipsoid's water.) In the scenario's water and gravity, or for a vehicle file alone in
        fresh water and standard gravity, as _check_mass."""
        alone = rho is None
        rho = 1000.0 if rho is None else rho
        g = STANDARD_GRAVITY_M_S2 if g is None else g
        L, D = self.hull.length_m, self.hull.diameter_m
        weight_n = self.mass_kg * g
        volume_m3 = cylinder_volume_m3(L, D)
        low, high = -weight_n, rho * g * volume_m3 - weight_n
        slack_n = 1e-9 * rho * g * volume_m3  # a bound typed as computed elsewhere, rounded otherwise
        if low - slack_n <= self.net_buoyancy_n <= high + slack_n:
            return
        where = ("a vehicle file alone is checked in fresh water and standard gravity" if alone else
                 "the scenario's environment.water_density_kg_m3 and gravity_m_s2")
        what = ("less than -m g: the buoyancy B = W + net_buoyancy_n would be negative, and the buoyancy of "
                "displaced water, rho g V, never is" if self.net_buoyancy_n < low else
                "more than the hull can give: the buoyancy B = W + net_buoyancy_n would be more than that of the "
                "cylinder L x D around the hull, which holds any hull of that size")
        raise FieldError("net_buoyancy_n",
                         f"{self.net_buoyancy_n:g} N is {what}; expected {low:.4g} to {high:.4g} N: from -m g "
                         f"(B = 0; mass_kg {self.mass_kg:g} kg, g = {g:g} m/s^2) to rho g pi/4 L D^2 - m g (hull "
                         f"{L:g} x {D:g} m: {volume_m3:.4g} m^3, {rho * g * volume_m3:.4g} N of buoyancy at rho = "
                         f"{rho:g} kg/m^3) ({where})")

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
