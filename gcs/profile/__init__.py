"""Mission profiles: YAML files parsed once into validated, frozen pydantic dataclasses.

:func:`load_profile` checks every key and value (overrides, nested or dotted, merged first;
:func:`parse_overrides` reads ``KEY=VALUE``) and returns a :class:`Profile`; anything wrong raises
:class:`ProfileError`, one line naming the file, key path, what was expected and the line::

    profiles/x.yaml: controller.smc.kappa: expected a positive number, got -1 (line 23)

Everything stored is SI (m, rad, s, N, N·m); a YAML key ``*_deg`` is degrees, stored in radians as
``*_rad`` (trajectory angle values under the plain name). Per-axis values are a number or {axis:
number}, stored as a 6-tuple in DOF order :data:`AXES`. ``profiles/*.yaml`` document every key.

A plant overlay (``gcs identify``'s identified ``sim.vehicle`` / ``sim.thrusters``) is read by :func:`load_plant`
(a :class:`gcs.profile.plant.Plant`: not a profile section, so not exported here) and flown with
:func:`load_with_plant`: over the profile, under the overrides.
"""

from gcs.errors import ProfileError
from gcs.link.endpoint import Endpoint, parse_endpoint
from gcs.profile.control import (
    ControllerConfig,
    DepthHealthConfig,
    DifferentiatorConfig,
    EstimatorConfig,
    PIDGains,
    SMCGains,
    TBGConfig,
)
from gcs.profile.legs import Leg
from gcs.profile.plant import check_line, load_plant, load_with_plant
from gcs.profile.profile import Profile
from gcs.profile.run import ConnectionConfig, LoggingConfig, LoopConfig, MissionConfig, OutputConfig, SafetyConfig
from gcs.profile.sim import SimConfig
from gcs.profile.trajectory import (
    AlongPathRef,
    CircleRef,
    ConstantRef,
    HoldRef,
    LawnmowerRef,
    MoveRef,
    SinusoidRef,
    TrajectoryConfig,
    WaypointsRef,
)
from gcs.profile.types import AXES
from gcs.profile.yaml_io import (
    dump_profile,
    fleet_members,
    load_profile,
    parse_overrides,
    parse_profile,
    profile_to_dict,
)

__all__ = [
    "AXES", "ProfileError", "Endpoint", "parse_endpoint", "ConnectionConfig", "OutputConfig", "LoopConfig",
    "Leg", "MissionConfig", "ControllerConfig", "PIDGains", "SMCGains", "TBGConfig", "DifferentiatorConfig",
    "EstimatorConfig", "DepthHealthConfig", "TrajectoryConfig", "ConstantRef", "HoldRef", "SinusoidRef", "MoveRef",
    "WaypointsRef", "AlongPathRef", "CircleRef", "LawnmowerRef", "SafetyConfig", "LoggingConfig", "SimConfig",
    "Profile", "load_profile", "parse_profile", "profile_to_dict", "dump_profile", "parse_overrides", "fleet_members",
    "load_plant", "load_with_plant", "check_line",
]
