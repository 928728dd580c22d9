"""The scenario's `environment`, `initial_state` and `sensors` sections: the water, the start of
the run (NED world frame, body FRD rates) and the navigation sensors the plant models."""
from __future__ import annotations

import math

from pydantic import Field, NonNegativeFloat, PositiveFloat, model_validator

from auvsim.schema.base import FieldError, Strict, Vec3


WATER_DENSITY_RANGE_KG_M3 = (900.0, 1300.0)  # any water a vehicle dives in, fresh (1000) to brine


class CurrentProfileRow(Strict):
    depth_m: float = Field(..., description="depth below the surface [m] (NED: positive down); the rows' depths "
                                            "strictly increasing")
    speed_m_s: NonNegativeFloat = Field(..., description="horizontal speed of the water over ground at this "
                                                         "depth [m/s]")
    direction_deg: float = Field(..., description="direction the water flows towards, clockwise from north [deg] "
                                                  "(90: towards east; the oceanographers' convention), within "
                                                  "-360 to 360")


class GaussMarkovSpeed(Strict):
    mean_m_s: NonNegativeFloat = Field(..., description="the speed's mean, to which it decays [m/s]")
    std_m_s: NonNegativeFloat = Field(0.0, description="the speed's long-run (stationary) standard deviation "
                                                       "sigma [m/s], not a per-step one: the statistics do not "
                                                       "depend on the physics step")
    mu_per_s: PositiveFloat = Field(..., description="the rate mu at which a deviation decays [1/s]: "
                                                     "autocorrelation exp(-mu tau), correlation time 1/mu")
    min_m_s: float | None = Field(None, description="lower limit the speed is clamped to [m/s]; none if absent "
                                                    "(the closed forms hold while no limit is reached)")
    max_m_s: float | None = Field(None, description="upper limit the speed is clamped to [m/s]; none if absent")


class GaussMarkovDirection(Strict):
    mean_deg: float = Field(..., description="the direction's mean, towards which the water flows, clockwise from "
                                             "north [deg] (90: towards east), within -360 to 360")
    std_deg: NonNegativeFloat = Field(0.0, description="the direction's long-run standard deviation [deg]; 0: "
                                                       "a fixed direction")
    mu_per_s: PositiveFloat = Field(..., description="the rate mu at which a deviation decays [1/s]")
    min_deg: float | None = Field(None, description="lower limit the direction is clamped to [deg]; none if absent")
    max_deg: float | None = Field(None, description="upper limit the direction is clamped to [deg]; none if absent")


class CurrentGaussMarkov(Strict):
    """A horizontal current whose speed and direction are first-order Gauss-Markov processes, each
    decaying to its own mean, x(k+1) = mean + exp(-mu dt) (x(k) - mean) + sigma sqrt(1 - exp(-2 mu dt))
    N(0, 1), drawn every physics step from the scenario's seed."""
    speed: GaussMarkovSpeed = Field(..., description="the current's speed [m/s]")
    direction: GaussMarkovDirection = Field(..., description="the current's direction [deg]")

    @model_validator(mode="after")
    def _limits(self) -> "CurrentGaussMarkov":
        for name, part, unit in (("speed", self.speed, "m_s"), ("direction", self.direction, "deg")):
            mean, low, high = getattr(part, f"mean_{unit}"), getattr(part, f"min_{unit}"), getattr(part, f"max_{unit}")
            if low is not None and low > mean:
                raise FieldError(f"{name}.min_{unit}", f"{low:g} is above the mean {mean:g}: expected a lower "
                                                       f"limit at or below mean_{unit}")
            if high is not None and high < mean:
                raise FieldError(f"{name}.max_{unit}", f"{high:g} is below the mean {mean:g}: expected an upper "
                                                       f"limit at or above mean_{unit}")
        if abs(self.direction.mean_deg) > 360.0:
            raise FieldError("direction.mean_deg", f"{self.direction.mean_deg:g} deg is more than a turn: expected "
                                                   f"a direction within -360 to 360 deg")
        return self

    def si(self) -> dict:
        """The plant's keys, SI units (radians)."""
        s, d = self.speed, self.direction
        rad = (lambda x: None if x is None else math.radians(x))
        return {"speed": {"mean_m_s": s.mean_m_s, "std_m_s": s.std_m_s, "mu_per_s": s.mu_per_s,
                          "min_m_s": s.min_m_s, "max_m_s": s.max_m_s},
                "direction": {"mean_rad": math.radians(d.mean_deg), "std_rad": math.radians(d.std_deg),
                              "mu_per_s": d.mu_per_s, "min_rad": rad(d.min_deg), "max_rad": rad(d.max_deg)}}


class Environment(Strict):
    water_density_kg_m3: PositiveFloat = Field(
        1000.0, description="density of the water rho [kg/m^3], 900 to 1300: buoyancy, added mass from strip "
                            "theory and drag from C_D (fresh water 1000, sea water about 1025)")
    gravity_m_s2: PositiveFloat = Field(
        9.81, description="gravitational acceleration g [m/s^2], along +z of the NED world frame (down)")
    current_ned_m_s: Vec3 = Field(
        (0.0, 0.0, 0.0), description="uniform, constant water current (north, east, down) in the NED world frame "
                                     "[m/s]; the hydrodynamics act on the velocity relative to the water. "
                                     "current_profile and current_gauss_markov add to it")
    current_profile: list[CurrentProfileRow] | None = Field(
        None, description="horizontal current against depth, added to current_ned_m_s: rows {depth_m, speed_m_s, "
                          "direction_deg}, depths strictly increasing; the north and east components are "
                          "interpolated linearly between rows at the CG's depth and held above the first and "
                          "below the last row; none if absent")
    current_gauss_markov: CurrentGaussMarkov | None = Field(
        None, description="horizontal current whose speed and direction are first-order Gauss-Markov processes "
                          "with explicit means, added to current_ned_m_s and current_profile, the same at every "
                          "depth, seeded by the scenario's seed; none if absent")
    seabed_depth_m: PositiveFloat = Field(
        50.0, description="depth of the flat seabed below the surface [m] (NED: positive down); altitude is "
                          "measured to it")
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
        rows = self.current_profile
        if rows is not None:
            if not rows:
                raise FieldError("current_profile", "an empty table: expected at least one row {depth_m, "
                                                    "speed_m_s, direction_deg}, or no current_profile")
            for i, row in enumerate(rows):
                if i and not row.depth_m > rows[i - 1].depth_m:
                    raise FieldError(f"current_profile.{i}.depth_m",
                                     f"{row.depth_m:g} m after {rows[i - 1].depth_m:g} m: expected the rows' "
                                     f"depths strictly increasing")
                if abs(row.direction_deg) > 360.0:
                    raise FieldError(f"current_profile.{i}.direction_deg",
                                     f"{row.direction_deg:g} deg is more than a turn: expected a direction within "
                                     f"-360 to 360 deg")
        return self

    def plant_si(self) -> dict:
        """This section as the plant reads it: SI units, directions in radians."""
        env = self.model_dump(mode="json")
        if self.current_profile is not None:
            env["current_profile"] = [{"depth_m": r.depth_m, "speed_m_s": r.speed_m_s,
                                       "direction_rad": math.radians(r.direction_deg)} for r in self.current_profile]
        if self.current_gauss_markov is not None:
            env["current_gauss_markov"] = self.current_gauss_markov.si()
        return env


class InitialState(Strict):
    position_ned_m: Vec3 = Field(
        (0.0, 0.0, 0.0), description="position of the CG at t = 0 (north, east, down) in the NED world frame [m]; "
                                     "depth 0 is the surface")
    rpy_deg: Vec3 = Field(
        (0.0, 0.0, 0.0), description="attitude at t = 0 as roll, pitch, yaw (Z-Y-X Euler angles, body FRD relative "
                                     "to NED) [deg], each within -360 to 360")
    velocity_body_m_s: Vec3 = Field(
        (0.0, 0.0, 0.0), description="linear velocity at t = 0 (u, v, w) in body FRD [m/s]")
    angular_velocity_body_rad_s: Vec3 = Field(
        (0.0, 0.0, 0.0), description="angular velocity at t = 0 (p, q, r) in body FRD [rad/s]")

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
    resolution_m: NonNegativeFloat = Field(
        0.0, description="quantisation step of the reading [m] (rounded to the nearest step); 0: none; thesis "
                         "table 6.3: 0.1 m")
    noise_std_m: NonNegativeFloat = Field(
        0.0, description="standard deviation of zero-mean Gaussian noise added to the reading [m] (seeded by the "
                         "scenario's seed); 0: none")

    def _resolution_and_noise_si(self) -> tuple[float, float]:
        return self.resolution_m, self.noise_std_m


class AngleSensor(_Sensor):
    resolution_deg: NonNegativeFloat = Field(
        0.0, description="quantisation step of the reading [deg]; 0: none; thesis table 6.3: 0.6 deg (yaw)")
    noise_std_deg: NonNegativeFloat = Field(
        0.0, description="standard deviation of zero-mean Gaussian noise added to the reading [deg]; 0: none")

    def _resolution_and_noise_si(self) -> tuple[float, float]:
        return math.radians(self.resolution_deg), math.radians(self.noise_std_deg)


class VelocitySensor(_Sensor):
    resolution_m_s: NonNegativeFloat = Field(0.0, description="quantisation step of the reading [m/s]; 0: none")
    noise_std_m_s: NonNegativeFloat = Field(
        0.0, description="standard deviation of zero-mean Gaussian noise added to the reading [m/s]; 0: none")

    def _resolution_and_noise_si(self) -> tuple[float, float]:
        return self.resolution_m_s, self.noise_std_m_s


class RateSensor(_Sensor):
    resolution_deg_s: NonNegativeFloat = Field(0.0, description="quantisation step of the reading [deg/s]; 0: none")
    noise_std_deg_s: NonNegativeFloat = Field(
        0.0, description="standard deviation of zero-mean Gaussian noise added to the reading [deg/s]; 0: none")

    def _resolution_and_noise_si(self) -> tuple[float, float]:
        return math.radians(self.resolution_deg_s), math.radians(self.noise_std_deg_s)


class Sensors(Strict):
    """Ideal by default; thesis table 6.3: 0.1 m, 0.6 deg, 250 ms delay, 0.01 s rate."""
    position: LinearSensor = Field(
        LinearSensor(), description="horizontal position (north, east) in the NED world frame [m] (AUV_NAV "
                                    "VALID_POSITION)")
    depth: LinearSensor = Field(LinearSensor(), description="depth of the CG below the surface [m] (VALID_DEPTH)")
    altitude: LinearSensor = Field(
        LinearSensor(), description="height of the CG above the seabed [m] (VALID_ALTITUDE)")
    attitude: AngleSensor = Field(AngleSensor(), description="roll and pitch [deg] (VALID_ATTITUDE)")
    heading: AngleSensor = Field(
        AngleSensor(), description="heading (yaw) from north clockwise [deg] (VALID_HEADING)")
    velocity: VelocitySensor = Field(
        VelocitySensor(), description="linear velocity in body FRD [m/s] (VALID_VELOCITY)")
    angular_velocity: RateSensor = Field(
        RateSensor(), description="angular rates in body FRD [deg/s] (VALID_ANGULAR_VELOCITY)")
