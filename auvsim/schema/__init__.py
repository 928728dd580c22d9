"""Scenario and vehicle file schema (pydantic): units in field names, SI inside, frames NED/FRD.

Every model forbids unknown keys. `load_scenario` reads a scenario file (and the files it
`extends:`), the vehicle file it names and the overrides it gives, and returns a validated
`ResolvedScenario`, or raises `ScenarioError` naming the file, the field path and what was
expected. One module per part, each importing only those above it:

    base          the strict base model, vectors, the errors
    vehicle       the vehicle file: hull, mass, added mass, damping, thrusters
    environment   environment, initial_state, sensors
    clock         clock, processes
    commanders    autopilot, open_loop
    references    the scripted references schedule
    mission       mission, success
    feasibility   checks of a scenario with its vehicle (the only importer of autopilot.core)
    plant_config  the plant's config, serialised from a resolved scenario
    scenario      the top level, checks across sections, ResolvedScenario
    messages      error messages naming the file and field
    yaml_files    reading a YAML file within the loading limits
    loading       load_scenario, load_vehicle, extends:, the JSON Schema
    estimate      what a run will take (ticks, log bytes, wall time)
    docs          the file reference docs/scenario.md, generated from the models

The names below are the public API; import them from `auvsim.schema`.
"""
from auvsim.schema.base import DOFS, FieldError, ScenarioError, Strict, Vec2, Vec3
from auvsim.schema.clock import EXTERNAL_ROLE_NAMES, MAX_PHYSICS_TIMESTEP_S, Clock, Processes
from auvsim.schema.commanders import (Autopilot, AutopilotDofs, ComputationalDelay, DofGains, OpenLoop, OpenLoopStep,
                                      ReferenceModelConfig)
from auvsim.schema.environment import (WATER_DENSITY_RANGE_KG_M3, AngleSensor, Environment, InitialState, LinearSensor,
                                       RateSensor, Sensors, VelocitySensor)
from auvsim.schema.estimate import (CAP_LOG_BYTES, CAP_SIMULATED_S, LONG_RUN_LOG_BYTES, LONG_RUN_SIMULATED_S,
                                    RunEstimate, _duration, _size, _thruster_messages_bytes, describe_run,
                                    estimate_run, free_bytes_at, run_size_problem)
from auvsim.schema.feasibility import MODE_LOOPS, SENSOR_OF_BIT, quadratic_drag, top_speed_m_s
from auvsim.schema.loading import (EXTENDS_KEY, MAX_EXTENDS, SHIPPED_VEHICLES_DIR, VEHICLE_SUFFIXES, ScenarioChain,
                                   find_vehicle_file, is_vehicle_file, json_schema, load_scenario, load_vehicle,
                                   read_scenario_chain, shipped_vehicles, standalone_mapping, vehicle_candidates)
from auvsim.schema.mission import (MAX_COVERAGE_CELLS, FieldOfView, Fraction, Mission, MissionArea, MissionCamera,
                                   MissionDetection, MissionLanes, MissionLegTimeout, MissionOrigin, MissionPoint,
                                   MissionRectangle, MissionSurvey, MissionTolerances, MissionTransit, Overlap, Success,
                                   TrackingLimits, coverage_cells)
from auvsim.schema.references import REFERENCE_MODE_FIELDS, DofEnables, ReferenceStep
from auvsim.schema.scenario import INT64_MAX, MAX_DURATION_S, ResolvedScenario, Scenario, VehicleRef
from auvsim.schema.vehicle import (MASS_BAND, THRUSTER_MARGIN_M, AddedMass, Damping, DampingDof, Hull, Inertia, Lag,
                                   PerDof, Thruster, ThrusterFields, ThrusterSite, Vehicle)
from auvsim.schema.yaml_files import (MAX_ALIAS_NODES, MAX_FILE_BYTES, MAX_NESTING, deep_merge, read_yaml,
                                      yaml_value)

