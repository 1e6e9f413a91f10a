"""Mission profiles: YAML files parsed once into validated, frozen pydantic dataclasses.

A mission is scripted as a YAML profile (``profiles/*.yaml`` are commented and double as the
documentation). :func:`load_profile` checks every key and value and returns a
:class:`Profile`; anything wrong raises :class:`ProfileError`, one line naming the file, the
key path, what was expected and the line::

    profiles/x.yaml: controller.smc.kappa: expected a positive number, got -1 (line 23)

Everything stored is SI (m, rad, s, N, N·m). A YAML key ending in ``_deg`` is degrees, stored
in radians as ``*_rad`` (``sim.initial_yaw_deg`` -> ``SimConfig.initial_yaw_rad``); trajectory
values on angle axes are written ``offset_deg`` etc. and stored in radians under the plain
name. Gains are SI; the paper (González-García et al., "Experimental Validation of a
Model-Free High-Order Sliding Mode Controller with Finite-Time Convergence for Trajectory
Tracking of AUVs", eq. 34 and 37) gives them without units, and the ``paper-*`` profiles keep
those numbers read as SI (NOTES 5).

Per-axis values are a number (all six axes) or {axis: number}, stored as a 6-tuple in DOF
order :data:`AXES`. Gains (``pid.*``, ``smc.alpha/ki/kd``, ``tbg.alpha_c``): >= 0, missing
axes 0, > 0 on the driven axes where a zero disables the law, stored as 0 on the undriven
axes. Strictly positive quantities (``tau_limit``, ``smc.kappa``, ``smc.boundary``,
``differentiator.lipschitz``): > 0, every driven axis given, the others filled with a valid
neutral value (inf, 5, 1, 1).

``load_profile(path, overrides)`` merges nested or dotted overrides (``{"controller.t_b_s":
3}``) before validation; :func:`parse_overrides` reads ``KEY=VALUE`` strings into one.
"""

from gcs.errors import ProfileError
from gcs.link.endpoint import Endpoint, parse_endpoint
from gcs.profile.document import MAX_FLEET, Profile
from gcs.profile.estimator import EstimatorConfig
from gcs.profile.fields import ANGLE_AXES, AXES, LENGTH_AXES, FrozenDict
from gcs.profile.models import (
    CONTROLLER_TYPES,
    DEPTH_SOURCES,
    MAX_LOOP_RATE_HZ,
    ConnectionConfig,
    ControllerConfig,
    DifferentiatorConfig,
    LoggingConfig,
    LoopConfig,
    MissionConfig,
    OutputConfig,
    PIDGains,
    SafetyConfig,
    SimConfig,
    SMCGains,
    TBGConfig,
)
from gcs.profile.trajectory import (
    AlongPathRef,
    CircleRef,
    ConstantRef,
    LawnmowerRef,
    MoveRef,
    PlaneRef,
    SinusoidRef,
    TrajectoryConfig,
    TrajectoryRef,
    WaypointsRef,
)
from gcs.profile.yaml_io import (
    dump_profile,
    fleet_members,
    load_profile,
    parse_overrides,
    parse_profile,
    profile_to_dict,
)

__all__ = [
    "AXES", "ANGLE_AXES", "LENGTH_AXES", "CONTROLLER_TYPES", "DEPTH_SOURCES", "MAX_LOOP_RATE_HZ", "MAX_FLEET",
    "ProfileError", "FrozenDict", "Endpoint", "ConnectionConfig", "OutputConfig", "LoopConfig", "PIDGains",
    "SMCGains", "TBGConfig", "ControllerConfig", "DifferentiatorConfig", "ConstantRef", "SinusoidRef", "MoveRef",
    "WaypointsRef", "AlongPathRef", "CircleRef", "LawnmowerRef", "TrajectoryRef", "PlaneRef", "TrajectoryConfig",
    "MissionConfig", "SafetyConfig", "LoggingConfig", "SimConfig", "Profile", "load_profile", "parse_profile",
    "profile_to_dict", "dump_profile", "parse_overrides", "parse_endpoint", "fleet_members",
    "EstimatorConfig",
]
