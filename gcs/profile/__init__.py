"""Mission profiles: YAML files parsed once into validated, frozen (pydantic) dataclasses.

An engineer scripts a mission as a YAML profile (see ``profiles/*.yaml``, which are
commented and double as documentation). :func:`load_profile` reads one, checks every key
and value, and returns a :class:`Profile`; anything wrong raises :class:`ProfileError`
whose message is one line naming the file, the key path and what was expected::

    profiles/x.yaml: controller.smc.kappa: expected a positive number, got -1 (line 23)

Units
-----
Everything stored is SI: metres, radians, seconds, newtons, newton-metres. In YAML, a key
that ends in ``_deg`` is in degrees and is stored converted to radians under the same name
ending in ``_rad`` (``sim.initial_yaw_deg`` -> ``SimConfig.initial_yaw_rad``). Trajectory
keys on angle axes (roll, pitch, yaw) are written with ``_deg`` (``offset_deg``) and stored
in radians under the plain name (``SinusoidRef.offset``); on length axes (x, y, z) they are
plain metres.

Controller gains are SI (N per m, N·m per rad, ...). The paper (CITATION, eq. 34 and 37) gives its gains without
units; the shipped ``paper-*`` profiles keep those numbers "read as SI" (NOTES 5), and what
they do is reported as it comes out rather than tuned away.

Per-axis values
---------------
Written either as a number (all six axes) or as a mapping axis name -> number; stored as
a 6-tuple of floats in DOF order :data:`AXES` (x, y, z, roll, pitch, yaw). Two kinds:

* gains (``pid.kp/ki/kd``, ``smc.alpha/ki/kd``, ``tbg.alpha_c``): >= 0, missing axes = 0,
  required > 0 on the driven axes where a zero would disable the law; stored as 0 on the
  axes not in ``controller.axes``, so those axes get zero demand by construction;
* strictly positive quantities (``tau_limit``, ``smc.kappa``, ``smc.boundary``,
  ``differentiator.lipschitz``): every value given must be > 0 and every driven axis must
  be given; the undriven axes not named are filled with a valid neutral value (inf for
  ``tau_limit``, 5 for ``kappa``, 1 for ``boundary`` and ``lipschitz``), so the tuples can
  be handed to :mod:`gcs.control` as they are.

Overrides
---------
``load_profile(path, overrides)`` merges ``overrides`` into the file's data before
validation. Keys may be nested mappings or dotted paths (``{"controller.t_b_s": 3}``);
:func:`parse_overrides` turns ``KEY=VALUE`` strings (values read as YAML scalars) into
such a dict for a command line.

This module does no I/O except :func:`load_profile` reading the one file, and reads no
clock.
"""

from gcs.errors import ProfileError
from gcs.link.endpoint import Endpoint, parse_endpoint
from gcs.profile.document import MAX_FLEET, Profile
from gcs.profile.fields import AXES, FrozenDict
from gcs.profile.models import (
    ANGLE_AXES,
    CONTROLLER_TYPES,
    DEPTH_SOURCES,
    LENGTH_AXES,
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
]
