"""Mission profiles: YAML files parsed once into validated, frozen dataclasses.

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

Controller gains are SI (N per m, N·m per rad, ...). The paper (Guerrero et al., model-free
high-order SMC with predefined-time convergence, eq. 34 and 37) gives its gains without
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

from __future__ import annotations

import difflib
import math
import re
from collections.abc import Iterable, Iterator, Mapping
from dataclasses import MISSING, dataclass, field, fields
from pathlib import Path
from typing import Any, ClassVar, Union

import yaml

__all__ = [
    "AXES",
    "ANGLE_AXES",
    "LENGTH_AXES",
    "CONTROLLER_TYPES",
    "DEPTH_SOURCES",
    "MAX_LOOP_RATE_HZ",
    "ProfileError",
    "FrozenDict",
    "Endpoint",
    "ConnectionConfig",
    "OutputConfig",
    "LoopConfig",
    "PIDGains",
    "SMCGains",
    "TBGConfig",
    "ControllerConfig",
    "DifferentiatorConfig",
    "ConstantRef",
    "SinusoidRef",
    "MoveRef",
    "WaypointsRef",
    "TrajectoryRef",
    "TrajectoryConfig",
    "MissionConfig",
    "SafetyConfig",
    "LoggingConfig",
    "SimConfig",
    "Profile",
    "load_profile",
    "parse_profile",
    "profile_to_dict",
    "dump_profile",
    "parse_overrides",
    "parse_endpoint",
]

AXES: tuple[str, ...] = ("x", "y", "z", "roll", "pitch", "yaw")
"""DOF order of every per-axis tuple, index 0..5 (Fossen's eta = [x, y, z, phi, theta, psi])."""
LENGTH_AXES: tuple[str, ...] = ("x", "y", "z")
ANGLE_AXES: tuple[str, ...] = ("roll", "pitch", "yaw")

CONTROLLER_TYPES: tuple[str, ...] = ("pid", "asmc", "smcft")
OUTPUT_MODES: tuple[str, ...] = ("manual_control", "rc_override")
SWITCHING_MODES: tuple[str, ...] = ("sign", "sat")
DIFFERENTIATOR_TYPES: tuple[str, ...] = ("levant", "euler")
DIFFERENTIATOR_INITS: tuple[str, ...] = ("first_sample", "zero")
DEPTH_SOURCES: tuple[str, ...] = (
    "scaled_pressure2",
    "scaled_pressure",
    "global_position_int",
    "vfr_hud",
    "local_position_ned",
)
TRAJECTORY_TYPES: tuple[str, ...] = ("constant", "sinusoid", "move", "waypoints", "along_path")
PLANE_TYPES: tuple[str, ...] = ("circle", "lawnmower")

MAX_LOOP_RATE_HZ = 100.0
"""Above this the MAVLink link cannot carry the commands (one MANUAL_CONTROL per tick)."""

BATTERY_RANGE_V = (12.0, 16.8)
"""The T200 tables cover 12-16 V; a 4S pack ranges from ~12 V (empty) to 16.8 V (full)."""

Vec6 = tuple[float, float, float, float, float, float]


def _axes_vec(**values: float) -> Vec6:
    """Per-axis tuple from keyword values, missing axes 0 (used for defaults)."""
    return tuple(float(values.get(a, 0.0)) for a in AXES)  # type: ignore[return-value]


# --------------------------------------------------------------------------------------
# Errors
# --------------------------------------------------------------------------------------


from gcs.errors import ProfileError  # noqa: E402 - re-exported: callers import it from here
from gcs.link.endpoint import Endpoint, parse_endpoint  # noqa: E402 - re-exported


class _Invalid(Exception):
    """Internal: a validation failure at a key path, before the file name is attached."""

    def __init__(self, path: tuple, problem: str) -> None:
        super().__init__(problem)
        self.path = path
        self.problem = problem


def _one_line(text: str) -> str:
    return " ".join(str(text).split())


def _format_path(path: Iterable) -> str:
    out = ""
    for part in path:
        if isinstance(part, int):
            out += f"[{part}]"
        else:
            out += ("." if out else "") + str(part)
    return out


def _show(value: Any) -> str:
    """A short, one-line, YAML-flavoured rendering of a value for error messages."""
    if value is None:
        return "null"
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        if math.isnan(value):
            return ".nan"
        if math.isinf(value):
            return ".inf" if value > 0 else "-.inf"
        return repr(value)
    if isinstance(value, int):
        return repr(value)
    if isinstance(value, str):
        text = repr(value)
        return text if len(text) <= 50 else text[:47] + "...'"
    if isinstance(value, Mapping):
        return "a mapping"
    if isinstance(value, (list, tuple)):
        n = len(value)
        return f"a list of {n} item{'' if n == 1 else 's'}"
    text = f"{value!r} ({type(value).__name__})"
    return text if len(text) <= 60 else text[:57] + "..."


def _fail(path: tuple, problem: str) -> None:
    raise _Invalid(path, problem)


def _did_you_mean(word: str, choices: Iterable[str]) -> str:
    close = difflib.get_close_matches(str(word), list(choices), n=1, cutoff=0.6)
    return f"; did you mean {close[0]!r}?" if close else ""


# --------------------------------------------------------------------------------------
# Frozen free-form mapping (sim.vehicle)
# --------------------------------------------------------------------------------------


class FrozenDict(Mapping):
    """An immutable, hashable, picklable mapping (nested values frozen too).

    Used for ``sim.vehicle``, the free-form overrides handed to the simulator's own
    validator. :meth:`to_dict` gives back plain nested ``dict``/``list`` values.
    """

    __slots__ = ("_data", "_hash")

    def __init__(self, data: Mapping | Iterable = ()) -> None:
        items = dict(data)
        object.__setattr__(self, "_data", {k: _freeze(v) for k, v in items.items()})
        object.__setattr__(self, "_hash", None)

    def __getitem__(self, key: str) -> Any:
        return self._data[key]

    def __iter__(self) -> Iterator[str]:
        return iter(self._data)

    def __len__(self) -> int:
        return len(self._data)

    def __hash__(self) -> int:
        if self._hash is None:
            object.__setattr__(self, "_hash", hash(frozenset(self._data.items())))
        return self._hash

    def __eq__(self, other: object) -> bool:
        if isinstance(other, Mapping):
            return dict(self.items()) == dict(other.items())
        return NotImplemented

    def __setattr__(self, name: str, value: Any) -> None:
        raise AttributeError("FrozenDict is immutable")

    def __reduce__(self):
        return (FrozenDict, (self.to_dict(),))

    def __repr__(self) -> str:
        return f"FrozenDict({self._data!r})"

    def to_dict(self) -> dict:
        """Plain, mutable deep copy (dicts and lists)."""
        return {k: _thaw(v) for k, v in self._data.items()}


def _freeze(value: Any) -> Any:
    if isinstance(value, Mapping):
        return value if isinstance(value, FrozenDict) else FrozenDict(value)
    if isinstance(value, (list, tuple)):
        return tuple(_freeze(v) for v in value)
    return value


def _thaw(value: Any) -> Any:
    if isinstance(value, FrozenDict):
        return value.to_dict()
    if isinstance(value, Mapping):
        return {k: _thaw(v) for k, v in value.items()}
    if isinstance(value, tuple):
        return [_thaw(v) for v in value]
    return value


# --------------------------------------------------------------------------------------
# Dataclasses (the parsed, validated profile)
# --------------------------------------------------------------------------------------


@dataclass(frozen=True)
class ConnectionConfig:
    """``connection:`` — where the vehicle is and who we are on the MAVLink network.

    Attributes
    ----------
    url : str
        ``"sitl"`` or ``udpin:HOST:PORT`` / ``udpout:HOST:PORT`` / ``tcp:HOST:PORT`` /
        ``serial:PATH[:BAUD]`` (a bare ``/dev/...[:BAUD]`` or ``COMn[:BAUD]`` also works).
    gcs_sysid : int
        Our MAVLink system id, 1..255 (255 = the usual GCS id).
    gcs_compid : int
        Our component id, 0..255 (190 = MAV_COMP_ID_MISSIONPLANNER).
    vehicle_sysid : int or None
        Vehicle system id 1..255, or None = the first submarine heartbeat.
    heartbeat_timeout_s : float
        How long to wait for the first heartbeat at connect, s.
    """

    url: str = "sitl"
    gcs_sysid: int = 255
    gcs_compid: int = 190
    vehicle_sysid: int | None = None
    heartbeat_timeout_s: float = 5.0

    @property
    def endpoint(self) -> Endpoint:
        """The parsed :attr:`url`."""
        return parse_endpoint(self.url)


@dataclass(frozen=True)
class OutputConfig:
    """``output:`` — how demands reach ArduSub.

    Attributes
    ----------
    mode : str
        ``"manual_control"`` (MANUAL_CONTROL messages) or ``"rc_override"``
        (RC_CHANNELS_OVERRIDE).
    max_thrust_fraction : float
        Scale on the axis commands, in (0, 1].
    """

    mode: str = "manual_control"
    max_thrust_fraction: float = 1.0


@dataclass(frozen=True)
class LoopConfig:
    """``loop:`` — the control loop.

    Attributes
    ----------
    rate_hz : float
        Control rate, Hz, in (0, 100] (:data:`MAX_LOOP_RATE_HZ`). The paper ran at 10 Hz.
    """

    rate_hz: float = 10.0

    @property
    def period_s(self) -> float:
        """Nominal loop period, s."""
        return 1.0 / self.rate_hz


@dataclass(frozen=True)
class PIDGains:
    """``controller.pid:`` — eq. 33, tau_eta = -kp e - ki ∫e dt - kd e_dot.

    Attributes
    ----------
    kp, ki, kd : tuple of 6 float
        Per-axis gains (DOF order), each >= 0: N/m, N/(m s), N s/m on x, y, z and
        N·m/rad, N·m/(rad s), N·m s/rad on roll, pitch, yaw.
    """

    kp: Vec6
    ki: Vec6
    kd: Vec6


@dataclass(frozen=True)
class SMCGains:
    """``controller.smc:`` — eq. 35-37, shared by the asymptotic SMC and SMC-FT.

    Attributes
    ----------
    alpha : tuple of 6 float or None
        Constant sliding-surface slope (eq. 22), 1/s; required for ``asmc`` (> 0 on the
        controlled axes), not used by ``smcft`` (which uses the TBG's alpha(t)).
    kappa : tuple of 6 float
        Decay rate of S_d (eq. 23), 1/s, > 0 on the controlled axes.
    ki : tuple of 6 float
        K_i (eq. 25), >= 0, in units of S (m/s or rad/s) per s of integrated sign.
    kd : tuple of 6 float
        K_d (eq. 26), > 0 on the controlled axes: N s/m (x, y, z), N·m s/rad (angles).
    switching : str
        ``"sign"`` (the paper) or ``"sat"`` (boundary layer against chattering).
    boundary : tuple of 6 float or None
        Boundary-layer width phi in units of S, > 0; required when ``switching`` is
        ``"sat"``. It may also be present with ``"sign"`` (kept, unused): pass it to
        :class:`gcs.control.SlidingModeController` as ``phi`` only when switching is
        ``"sat"``.
    """

    ki: Vec6
    kd: Vec6
    alpha: Vec6 | None = None
    kappa: Vec6 = (5.0,) * 6  # type: ignore[assignment]
    switching: str = "sign"
    boundary: Vec6 | None = None


@dataclass(frozen=True)
class TBGConfig:
    """``controller.tbg:`` — the time-base generator gain alpha(t), eq. 27-29 (NOTES 1).

    Attributes
    ----------
    alpha0 : float
        > 0; the paper uses 1 + eps with 0 < eps << 1 (1.005). On the sliding surface
        e(t_b) = e(t0) (delta / (1 + delta))**alpha0.
    delta : float
        In (0, 1); the paper uses 0.001.
    alpha_c : tuple of 6 float
        Constant alpha after t_b, 1/s, > 0 on the controlled axes (paper: 10 depth, 5
        heading).
    """

    alpha0: float = 1.005
    delta: float = 0.001
    alpha_c: Vec6 = _axes_vec(z=10.0, roll=10.0, yaw=5.0)


@dataclass(frozen=True)
class ControllerConfig:
    """``controller:`` — which law drives which axes, and its gains.

    Attributes
    ----------
    type : str
        ``"pid"``, ``"asmc"`` (asymptotic SMC) or ``"smcft"`` (SMC with predefined-time
        convergence).
    t_b_s : float or None
        SMC-FT convergence time t_b, s after the controller starts (> 0, at least two
        loop periods, <= mission.duration_s); only for ``smcft`` (None otherwise).
    tau_limit : tuple of 6 float
        Per-axis clamp on tau_eta, N (x, y, z) or N·m (angles), > 0 on the controlled
        axes, may be inf.
    axes : tuple of str
        The DOF names the controller drives, in DOF order; the others get zero demand.
    pid : PIDGains or None
        Present when given (required for ``pid``).
    smc : SMCGains or None
        Present when given (required for ``asmc`` and ``smcft``).
    tbg : TBGConfig
        Used by ``smcft`` (defaults are the paper's).
    """

    type: str
    t_b_s: float | None = None
    tau_limit: Vec6 = (math.inf, math.inf, 80.0, 10.0, math.inf, 10.0)
    axes: tuple[str, ...] = ("z", "roll", "yaw")
    pid: PIDGains | None = None
    smc: SMCGains | None = None
    tbg: TBGConfig = TBGConfig()

    @property
    def active(self) -> tuple[bool, ...]:
        """Per-DOF mask (length 6, DOF order): True where the controller drives the axis."""
        return tuple(a in self.axes for a in AXES)

    @property
    def axis_indices(self) -> tuple[int, ...]:
        """DOF indices (0..5) of :attr:`axes`."""
        return tuple(AXES.index(a) for a in self.axes)


@dataclass(frozen=True)
class DifferentiatorConfig:
    """``differentiator:`` — how e_dot is estimated from sampled measurements.

    Attributes
    ----------
    type : str
        ``"levant"`` (eq. 38, robust exact differentiator) or ``"euler"`` (backward
        difference).
    lambda1, lambda2 : float
        Levant's gains for Lipschitz constant 1 (1.5 and 1.1, NOTES 9); scaled by
        L**0.5 and L per axis. lambda1 > 0, lambda2 > 1.
    lipschitz : tuple of 6 float
        L per axis: bound on |f''| of the differentiated signal (m/s^2 or rad/s^2),
        > 0 on the controlled axes (Levant only).
    init : str
        ``"first_sample"`` (j0 starts at the first sample) or ``"zero"`` (the paper).
    lowpass_tau_s : float
        First-order low-pass time constant, s, >= 0; Euler only (must be 0 for Levant).
    """

    type: str = "levant"
    lambda1: float = 1.5
    lambda2: float = 1.1
    lipschitz: Vec6 = (1.0, 1.0, 1.0, 5.0, 1.0, 5.0)
    init: str = "first_sample"
    lowpass_tau_s: float = 0.0


@dataclass(frozen=True)
class ConstantRef:
    """``{type: constant, value | value_deg}`` — a constant reference.

    Attributes
    ----------
    value : float
        m on x, y, z; rad on roll, pitch, yaw.
    """

    kind: ClassVar[str] = "constant"
    value: float


@dataclass(frozen=True)
class SinusoidRef:
    """``{type: sinusoid, ...}`` — eq. 31: offset + amplitude sin(2 pi t / period_s + phase).

    Attributes
    ----------
    offset, amplitude : float
        m on x, y, z; rad on angle axes (written ``offset_deg``, ``amplitude_deg``).
        amplitude >= 0.
    period_s : float
        Period T, s (NOTES 4: omega = 2 pi / T), > 0.
    phase_rad : float
        Phase at t = 0, rad (written ``phase_deg``).
    """

    kind: ClassVar[str] = "sinusoid"
    offset: float
    amplitude: float
    period_s: float
    phase_rad: float = 0.0


@dataclass(frozen=True)
class MoveRef:
    """``{type: move, target | target_deg, duration_s}`` — a smooth move from the value
    measured when the controller starts to ``target``.

    Attributes
    ----------
    target : float
        m on x, y, z; rad on angle axes.
    duration_s : float
        > 0 and <= mission.duration_s.
    """

    kind: ClassVar[str] = "move"
    target: float
    duration_s: float


@dataclass(frozen=True)
class WaypointsRef:
    """``{type: waypoints, points | points_deg: [[t_s, value], ...]}``.

    Attributes
    ----------
    points : tuple of (t_s, value)
        At least two points, times >= 0 and strictly increasing (s after the controller
        starts); values in m on x, y, z and rad on angle axes.
    """

    kind: ClassVar[str] = "waypoints"
    points: tuple[tuple[float, float], ...]


@dataclass(frozen=True)
class AlongPathRef:
    """``yaw: {type: along_path, offset_deg: 0}`` — heading along the ``plane`` path's tangent
    (plus ``offset_rad``: pi flies it backwards). Only for yaw, and only with ``plane``."""

    kind: ClassVar[str] = "along_path"
    offset_rad: float = 0.0


TrajectoryRef = Union[ConstantRef, SinusoidRef, MoveRef, WaypointsRef, AlongPathRef]


@dataclass(frozen=True)
class CircleRef:
    """``plane: {type: circle, center: [x, y], radius, period_s, clockwise, start_deg}`` (m, s, NED).

    Attributes
    ----------
    center : (float, float)
        Centre (m): x north, y east.
    radius : float
        m, > 0.
    period_s : float
        One lap, s, > 0.
    clockwise : bool
        Seen from above.
    start_rad : float
        Bearing of the start point from the centre (written ``start_deg``; 0 = north).
    """

    kind: ClassVar[str] = "circle"
    center: tuple[float, float]
    radius: float
    period_s: float
    clockwise: bool = True
    start_rad: float = 0.0


@dataclass(frozen=True)
class LawnmowerRef:
    """``plane: {type: lawnmower, origin: [x, y], length, spacing, legs, speed_mps, turn_s}``.

    Legs along x of ``length`` m, alternately +x and -x, stepping ``spacing`` m in +y;
    the vehicle stops and turns at each corner for ``turn_s`` s.
    """

    kind: ClassVar[str] = "lawnmower"
    origin: tuple[float, float]
    length: float
    spacing: float
    legs: int
    speed_mps: float
    turn_s: float = 5.0


PlaneRef = Union[CircleRef, LawnmowerRef]
_TRAJECTORY_CLASSES: dict[str, type] = {
    "constant": ConstantRef,
    "sinusoid": SinusoidRef,
    "move": MoveRef,
    "waypoints": WaypointsRef,
    "along_path": AlongPathRef,
}


@dataclass(frozen=True)
class TrajectoryConfig:
    """``trajectory:`` — one reference per driven axis (None = no reference).

    Attributes
    ----------
    x, y, z, roll, pitch, yaw : TrajectoryRef or None
        Every axis in ``controller.axes`` has one; the others have None. With ``plane``
        set, x and y are None (the path gives both).
    plane : PlaneRef or None
        A horizontal path for x and y together (circle, lawnmower).
    """

    x: TrajectoryRef | None = None
    y: TrajectoryRef | None = None
    z: TrajectoryRef | None = None
    roll: TrajectoryRef | None = None
    pitch: TrajectoryRef | None = None
    yaw: TrajectoryRef | None = None
    plane: PlaneRef | None = None

    def items(self) -> list[tuple[str, TrajectoryRef]]:
        """(axis name, reference) for the axes that have one, in DOF order."""
        return [(a, getattr(self, a)) for a in AXES if getattr(self, a) is not None]

    def by_index(self) -> dict[int, TrajectoryRef]:
        """{DOF index 0..5: reference} for the axes that have one."""
        return {AXES.index(a): ref for a, ref in self.items()}


@dataclass(frozen=True)
class MissionConfig:
    """``mission:`` — what a run does.

    Attributes
    ----------
    duration_s : float
        Length of the controlled run, s, > 0.
    arm, disarm_at_end : bool
        Arm before, disarm after.
    depth_source : str
        Which MAVLink message gives depth: one of :data:`DEPTH_SOURCES`
        (``scaled_pressure2`` = the Bar30 on ArduSub).
    """

    duration_s: float = 60.0
    arm: bool = True
    disarm_at_end: bool = True
    depth_source: str = "scaled_pressure2"


@dataclass(frozen=True)
class SafetyConfig:
    """``safety:`` — when to stop (the runtime neutralises and disarms).

    Attributes
    ----------
    heartbeat_timeout_s : float
        Vehicle heartbeat silence that stops the run, s, > 0.
    depth_stale_s, attitude_stale_s : float
        Age at which depth / attitude counts as stale, s, > 0.
    depth_frozen_s : float
        A depth reading repeated unchanged this long counts as a stuck sensor (heave
        neutral), s, > 0; ``.inf`` turns the check off. A live Bar30 jitters by a few
        tenths of a millimetre, so 3 s of identical readings means a frozen sensor.
    max_latency_s : float
        One-way link latency (half the TIMESYNC round trip) above which every axis is held
        neutral, s, > 0; a tether is ~1 ms, and a loop closed through 150 ms each way is
        no longer the loop that was tuned.
    min_depth_m, max_depth_m : float
        The depth envelope, m (positive down), min < max. Depth references must stay
        inside it.
    """

    heartbeat_timeout_s: float = 2.0
    depth_stale_s: float = 0.5
    attitude_stale_s: float = 0.5
    depth_frozen_s: float = 3.0
    max_latency_s: float = 0.15
    min_depth_m: float = -0.2
    max_depth_m: float = 10.0


@dataclass(frozen=True)
class LoggingConfig:
    """``logging:``.

    Attributes
    ----------
    dir : str
        Directory the run directories go under (relative paths are relative to the
        working directory of the run, not to the profile).
    tlog : bool
        Also record a MAVLink telemetry log.
    """

    dir: str = "runs"
    tlog: bool = True


@dataclass(frozen=True)
class SimConfig:
    """``sim:`` — the simulated world, used by dry runs (``connection.url: sitl``) only.

    Attributes
    ----------
    seed : int
        Seed of every random stream, >= 0.
    initial_depth_m : float
        Start depth, m, inside the safety envelope and above the floor.
    initial_yaw_rad : float
        Start heading, rad (written ``initial_yaw_deg``).
    battery_v : float
        Battery voltage, V, in [12, 16.8].
    floor_depth_m : float or None
        Floor depth, m, > 0, or None for open water.
    current_ned_mps : tuple of 3 float
        Constant water current, m/s, NED.
    current_sigma_mps : float
        Gauss-Markov current fluctuation, m/s, >= 0.
    depth_noise_m : float
        Depth sensor noise sigma, m, >= 0.
    vehicle : FrozenDict
        Free-form overrides for the simulator's own vehicle-parameter validator
        (``vehicle.to_dict()`` gives a plain dict).
    positioning : bool
        Whether the simulated vehicle has positioning (a DVL): LOCAL_POSITION_NED is sent
        only then. A stock BlueROV2 has none; x/y control needs it.
    """

    seed: int = 0
    initial_depth_m: float = 0.2
    initial_yaw_rad: float = math.radians(240.0)
    battery_v: float = 14.8
    floor_depth_m: float | None = None
    current_ned_mps: tuple[float, float, float] = (0.0, 0.0, 0.0)
    current_sigma_mps: float = 0.0
    depth_noise_m: float = 0.001
    vehicle: FrozenDict = field(default_factory=FrozenDict)
    positioning: bool = True


@dataclass(frozen=True)
class Profile:
    """A whole validated mission profile.

    Attributes
    ----------
    name : str
        Defaults to the file's stem.
    description : str
    connection, output, loop, controller, differentiator, trajectory, mission, safety,
    logging, sim : the sections, see their classes.
    source : str
        Where it was read from (file name or ``parse_profile``'s ``source``); not part of
        equality and not written by :func:`profile_to_dict`.
    """

    name: str
    controller: ControllerConfig
    trajectory: TrajectoryConfig
    description: str = ""
    connection: ConnectionConfig = ConnectionConfig()
    output: OutputConfig = OutputConfig()
    loop: LoopConfig = LoopConfig()
    differentiator: DifferentiatorConfig = DifferentiatorConfig()
    mission: MissionConfig = MissionConfig()
    safety: SafetyConfig = SafetyConfig()
    logging: LoggingConfig = LoggingConfig()
    sim: SimConfig = SimConfig()
    fleet: tuple | None = None  #: per-vehicle override mappings (FrozenDict); see :func:`fleet_members`
    source: str = field(default="<profile>", compare=False)


# --------------------------------------------------------------------------------------
# Value readers
# --------------------------------------------------------------------------------------

_MISSING = object()


class _Section:
    """A mapping at a key path: rejects unknown keys up front, then hands out values."""

    def __init__(
        self,
        value: Any,
        path: tuple,
        allowed: Iterable[str],
        hints: Mapping[str, str] | None = None,
        what: str = "a mapping",
    ) -> None:
        if value is None:
            value = {}
        if not isinstance(value, Mapping):
            _fail(path, f"expected {what}, got {_show(value)}")
        self.path = path
        self.data = value
        allowed = tuple(allowed)
        for key in value:
            if not isinstance(key, str):
                _fail(path + (str(key),), f"keys must be strings, got {_show(key)}")
            if key not in allowed:
                hint = (hints or {}).get(key)
                extra = f"; {hint}" if hint else _did_you_mean(key, allowed)
                _fail(
                    path + (key,),
                    f"unknown key (expected one of: {', '.join(allowed)}){extra}",
                )

    def at(self, key: str) -> tuple:
        return self.path + (key,)

    def has(self, key: str) -> bool:
        return key in self.data

    def get(self, key: str, default: Any = _MISSING, required: str | None = None) -> Any:
        if key in self.data:
            return self.data[key]
        if default is _MISSING:
            _fail(self.at(key), required or "required key is missing")
        return default


def _number(
    value: Any,
    path: tuple,
    *,
    low: float | None = None,
    high: float | None = None,
    low_open: bool = False,
    high_open: bool = False,
    allow_inf: bool = False,
    expected: str | None = None,
) -> float:
    """A real number (int or float, not bool, not NaN), optionally range-checked."""
    if expected is None:
        expected = _range_text(low, high, low_open, high_open)
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        _fail(path, f"expected {expected}, got {_show(value)}")
    x = float(value)
    if math.isnan(x) or (math.isinf(x) and not allow_inf):
        _fail(path, f"expected {expected}, got {_show(x)}")
    if low is not None and (x < low or (low_open and x == low)):
        _fail(path, f"expected {expected}, got {_show(value)}")
    if high is not None and (x > high or (high_open and x == high)):
        _fail(path, f"expected {expected}, got {_show(value)}")
    return x


def _range_text(low, high, low_open, high_open) -> str:
    if low is None and high is None:
        return "a number"
    if high is None:
        if low == 0 and low_open:
            return "a positive number"
        return f"a number {'>' if low_open else '>='} {_fmt(low)}"
    if low is None:
        return f"a number {'<' if high_open else '<='} {_fmt(high)}"
    return (
        f"a number in {'(' if low_open else '['}{_fmt(low)}, {_fmt(high)}"
        f"{')' if high_open else ']'}"
    )


def _fmt(x: float) -> str:
    return f"{x:g}"


def _positive(value: Any, path: tuple, allow_inf: bool = False) -> float:
    return _number(value, path, low=0.0, low_open=True, allow_inf=allow_inf)


def _nonneg(value: Any, path: tuple) -> float:
    return _number(value, path, low=0.0)


def _integer(value: Any, path: tuple, low: int, high: int | None = None) -> int:
    expected = f"an integer in {low}..{high}" if high is not None else f"an integer >= {low}"
    if isinstance(value, bool) or not isinstance(value, int):
        _fail(path, f"expected {expected}, got {_show(value)}")
    if value < low or (high is not None and value > high):
        _fail(path, f"expected {expected}, got {_show(value)}")
    return int(value)


def _boolean(value: Any, path: tuple) -> bool:
    if not isinstance(value, bool):
        _fail(path, f"expected true or false, got {_show(value)}")
    return value


def _string(value: Any, path: tuple, *, nonempty: bool = True) -> str:
    if not isinstance(value, str):
        _fail(path, f"expected a string, got {_show(value)}")
    if nonempty and not value.strip():
        _fail(path, "expected a non-empty string")
    return value


def _choice(value: Any, path: tuple, choices: tuple[str, ...]) -> str:
    expected = f"one of {', '.join(choices)}"
    if not isinstance(value, str) or value not in choices:
        hint = _did_you_mean(value, choices) if isinstance(value, str) else ""
        _fail(path, f"expected {expected}, got {_show(value)}{hint}")
    return value


def _per_axis(
    value: Any, path: tuple, *, positive: bool = False, allow_inf: bool = False, fill: float = 0.0
) -> tuple[list[float], set[str]]:
    """A per-axis value: a number (all axes) or {axis: number}; returns (values, given axes).

    Each given value must be >= 0 (``positive``: > 0); axes not given take ``fill``.
    """
    expected = (
        f"{'a positive number' if positive else 'a number >= 0'} or a mapping of axis name "
        f"to number (x, y, z, roll, pitch, yaw)"
    )
    low_open = positive

    def one(v: Any, p: tuple) -> float:
        return _number(v, p, low=0.0, low_open=low_open, allow_inf=allow_inf)

    if isinstance(value, Mapping):
        for key in value:
            if key not in AXES:
                _fail(
                    path + (key,) if isinstance(key, str) else path,
                    f"unknown axis {_show(key)} (expected one of: {', '.join(AXES)})"
                    + (_did_you_mean(key, AXES) if isinstance(key, str) else ""),
                )
        vec = [one(value[a], path + (a,)) if a in value else fill for a in AXES]
        return vec, set(value)
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        _fail(path, f"expected {expected}, got {_show(value)}")
    return [one(value, path)] * 6, set(AXES)


def _gain(
    value: Any, path: tuple, axes: tuple[str, ...], *, positive_on: tuple[str, ...] = (), why: str = ""
) -> Vec6:
    """A per-axis gain: >= 0, missing axes 0, > 0 on ``positive_on`` axes; stored as 0 on
    the axes the controller does not drive (so those get zero demand by construction)."""
    vec, given = _per_axis(value, path)
    for a in positive_on:
        if vec[AXES.index(a)] > 0:
            continue
        if a not in given:
            _fail(
                path + (a,),
                f"missing: {a} is in controller.axes, so it needs a positive value "
                f"(missing axes are 0){why}",
            )
        sub = path + (a,) if isinstance(value, Mapping) else path
        shown = value[a] if isinstance(value, Mapping) else value
        _fail(sub, f"expected a positive number on controlled axis {a}, got {_show(shown)}{why}")
    return tuple(v if a in axes else 0.0 for a, v in zip(AXES, vec))  # type: ignore[return-value]


def _positive_axes(
    value: Any, path: tuple, axes: tuple[str, ...], *, fill: float, allow_inf: bool = False, why: str = ""
) -> Vec6:
    """A strictly positive per-axis quantity (a limit, a rate, a width): every given value
    > 0; every axis in ``axes`` must be given; the others default to ``fill``."""
    vec, given = _per_axis(value, path, positive=True, allow_inf=allow_inf, fill=fill)
    for a in axes:
        if a not in given:
            _fail(path + (a,), f"missing: {a} is in controller.axes, so it needs a positive value{why}")
    return tuple(vec)  # type: ignore[return-value]


# --------------------------------------------------------------------------------------
# Section parsers
# --------------------------------------------------------------------------------------

def _parse_endpoint(url: Any, path: tuple) -> Endpoint:
    try:
        return parse_endpoint(url)
    except ValueError as err:
        _fail(path, str(err))
        raise  # unreachable: _fail raises


def _defaults(cls) -> dict[str, Any]:
    """Field defaults of a dataclass: the one place where the YAML defaults live."""
    out = {}
    for f in fields(cls):
        if f.default is not MISSING:
            out[f.name] = f.default
        elif f.default_factory is not MISSING:
            out[f.name] = f.default_factory()
    return out


_D_CONN = _defaults(ConnectionConfig)
_D_OUT = _defaults(OutputConfig)
_D_LOOP = _defaults(LoopConfig)
_D_CTRL = _defaults(ControllerConfig)
_D_SMC = _defaults(SMCGains)
_D_TBG = _defaults(TBGConfig)
_D_DIFF = _defaults(DifferentiatorConfig)
_D_MISSION = _defaults(MissionConfig)
_D_SAFETY = _defaults(SafetyConfig)
_D_LOG = _defaults(LoggingConfig)
_D_SIM = _defaults(SimConfig)


# Fills for the axes a strictly positive per-axis quantity does not name: the axes the
# controller does not drive (their gains are 0, so the value only has to be valid).
_FILL_TAU_LIMIT = math.inf  # no clamp where there is no demand
_FILL_KAPPA = 5.0  # the paper's kappa
_FILL_BOUNDARY = 1.0
_FILL_LIPSCHITZ = 1.0  # Levant's standard L
# The per-axis defaults cover z, roll and yaw only; they are parsed as if written so.
_DEFAULT_TAU_LIMIT = {"z": 80.0, "roll": 10.0, "yaw": 10.0}
_DEFAULT_ALPHA_C = {"z": 10.0, "roll": 10.0, "yaw": 5.0}
_DEFAULT_LIPSCHITZ = {"z": 1.0, "roll": 5.0, "yaw": 5.0}
_DEFAULT_NOTE = " (the default covers z, roll and yaw only)"


def _parse_connection(raw: Any, path: tuple) -> ConnectionConfig:
    s = _Section(raw, path, ("url", "gcs_sysid", "gcs_compid", "vehicle_sysid", "heartbeat_timeout_s"))
    url = s.get("url", _D_CONN["url"])
    _parse_endpoint(url, s.at("url"))
    gcs_sysid = _integer(s.get("gcs_sysid", _D_CONN["gcs_sysid"]), s.at("gcs_sysid"), 1, 255)
    gcs_compid = _integer(s.get("gcs_compid", _D_CONN["gcs_compid"]), s.at("gcs_compid"), 0, 255)
    vsys = s.get("vehicle_sysid", None)
    if vsys is not None:
        vsys = _integer(vsys, s.at("vehicle_sysid"), 1, 255)
        if vsys == gcs_sysid:
            _fail(
                s.at("vehicle_sysid"),
                f"equals connection.gcs_sysid ({gcs_sysid}); the GCS and the vehicle need "
                "distinct system ids",
            )
    hb = _positive(s.get("heartbeat_timeout_s", _D_CONN["heartbeat_timeout_s"]), s.at("heartbeat_timeout_s"))
    return ConnectionConfig(url, gcs_sysid, gcs_compid, vsys, hb)


def _parse_output(raw: Any, path: tuple) -> OutputConfig:
    s = _Section(raw, path, ("mode", "max_thrust_fraction"))
    mode = _choice(s.get("mode", _D_OUT["mode"]), s.at("mode"), OUTPUT_MODES)
    frac = _number(
        s.get("max_thrust_fraction", _D_OUT["max_thrust_fraction"]),
        s.at("max_thrust_fraction"),
        low=0.0,
        high=1.0,
        low_open=True,
    )
    return OutputConfig(mode, frac)


def _parse_loop(raw: Any, path: tuple) -> LoopConfig:
    s = _Section(raw, path, ("rate_hz",))
    value = s.get("rate_hz", _D_LOOP["rate_hz"])
    rate = _positive(value, s.at("rate_hz"))
    if rate > MAX_LOOP_RATE_HZ:
        _fail(
            s.at("rate_hz"),
            f"expected a number in (0, {MAX_LOOP_RATE_HZ:g}], got {_show(value)}: the link "
            f"cannot carry more than {MAX_LOOP_RATE_HZ:g} Hz of commands",
        )
    return LoopConfig(rate)


def _parse_axes(raw: Any, path: tuple) -> tuple[str, ...]:
    if not isinstance(raw, (list, tuple)):
        _fail(path, f"expected a list of axis names ({', '.join(AXES)}), got {_show(raw)}")
    if not raw:
        _fail(path, "expected at least one axis")
    seen: list[str] = []
    for i, name in enumerate(raw):
        if not isinstance(name, str) or name not in AXES:
            hint = _did_you_mean(name, AXES) if isinstance(name, str) else ""
            _fail(path + (i,), f"expected one of {', '.join(AXES)}, got {_show(name)}{hint}")
        if name in seen:
            _fail(path + (i,), f"axis {name} is listed twice")
        if name == "pitch":
            _fail(
                path + (i,),
                "pitch cannot be controlled: the vectored BlueROV2 frame has no pitch "
                "authority (ArduSub's pitch factors are all 0)",
            )
        seen.append(name)
    return tuple(a for a in AXES if a in seen)


def _parse_pid(raw: Any, path: tuple, axes: tuple[str, ...]) -> PIDGains:
    s = _Section(raw, path, ("kp", "ki", "kd"))
    gains = {k: _gain(s.get(k), s.at(k), axes) for k in ("kp", "ki", "kd")}
    for a in axes:
        i = AXES.index(a)
        if all(gains[k][i] == 0 for k in ("kp", "ki", "kd")):
            _fail(path, f"kp, ki and kd are all 0 on controlled axis {a}: it would get no demand")
    return PIDGains(**gains)


def _parse_smc(raw: Any, path: tuple, ctype: str, axes: tuple[str, ...]) -> SMCGains:
    s = _Section(raw, path, ("alpha", "kappa", "ki", "kd", "switching", "boundary"))
    alpha = None
    if s.has("alpha"):
        alpha = _gain(s.get("alpha"), s.at("alpha"), axes, positive_on=axes)
    elif ctype == "asmc":
        s.get("alpha", required="required when controller.type is asmc (the constant alpha, eq. 36)")
    kappa = _D_SMC["kappa"]
    if s.has("kappa"):
        kappa = _positive_axes(s.get("kappa"), s.at("kappa"), axes, fill=_FILL_KAPPA)
    ki = _gain(s.get("ki"), s.at("ki"), axes)
    kd = _gain(s.get("kd"), s.at("kd"), axes, positive_on=axes, why="; K_d = 0 gives no output")
    switching = _choice(s.get("switching", _D_SMC["switching"]), s.at("switching"), SWITCHING_MODES)
    boundary = None
    if s.has("boundary"):
        boundary = _positive_axes(s.get("boundary"), s.at("boundary"), axes, fill=_FILL_BOUNDARY)
    elif switching == "sat":
        s.get("boundary", required="required when controller.smc.switching is sat")
    return SMCGains(ki=ki, kd=kd, alpha=alpha, kappa=kappa, switching=switching, boundary=boundary)


def _parse_tbg(raw: Any, path: tuple, axes: tuple[str, ...], used: bool) -> TBGConfig:
    s = _Section(raw, path, ("alpha0", "delta", "alpha_c"))
    alpha0 = _number(
        s.get("alpha0", _D_TBG["alpha0"]),
        s.at("alpha0"),
        low=0.0,
        low_open=True,
        expected="a positive number (the paper uses 1 + eps, 0 < eps << 1, e.g. 1.005)",
    )
    delta = _number(s.get("delta", _D_TBG["delta"]), s.at("delta"), low=0.0, high=1.0, low_open=True, high_open=True)
    raw_c = s.get("alpha_c", _DEFAULT_ALPHA_C)
    alpha_c = _gain(
        raw_c, s.at("alpha_c"), axes, positive_on=axes if used else (),
        why="" if s.has("alpha_c") else _DEFAULT_NOTE,
    )
    return TBGConfig(alpha0, delta, alpha_c)


def _parse_controller(raw: Any, path: tuple, duration_s: float, rate_hz: float) -> ControllerConfig:
    s = _Section(raw, path, ("type", "t_b_s", "tau_limit", "pid", "smc", "tbg", "axes"))
    ctype = _choice(
        s.get("type", required=f"required key is missing (one of {', '.join(CONTROLLER_TYPES)})"),
        s.at("type"),
        CONTROLLER_TYPES,
    )
    axes = _parse_axes(s.get("axes", list(_D_CTRL["axes"])), s.at("axes"))

    t_b_s = s.get("t_b_s", None)
    if ctype == "smcft":
        if t_b_s is None:
            _fail(s.at("t_b_s"), "required when controller.type is smcft (the convergence time t_b, s)")
        t_b_s = _positive(t_b_s, s.at("t_b_s"))
        if t_b_s > duration_s:
            _fail(
                s.at("t_b_s"),
                f"{_fmt(t_b_s)} s is longer than mission.duration_s ({_fmt(duration_s)} s)",
            )
        if t_b_s < 2.0 / rate_hz:
            _fail(
                s.at("t_b_s"),
                f"{_fmt(t_b_s)} s is shorter than two loop periods at loop.rate_hz = "
                f"{_fmt(rate_hz)} (the time-base generator would not be sampled)",
            )
    elif t_b_s is not None:
        _fail(s.at("t_b_s"), f"only used by controller.type smcft, not {ctype} (remove it or set it to null)")

    tau_limit = _positive_axes(
        s.get("tau_limit", _DEFAULT_TAU_LIMIT), s.at("tau_limit"), axes,
        fill=_FILL_TAU_LIMIT, allow_inf=True, why="" if s.has("tau_limit") else _DEFAULT_NOTE,
    )

    pid = smc = None
    if s.get("pid", None) is not None:
        pid = _parse_pid(s.get("pid"), s.at("pid"), axes)
    elif ctype == "pid":
        _fail(s.at("pid"), "required when controller.type is pid (kp, ki, kd)")
    if s.get("smc", None) is not None:
        smc = _parse_smc(s.get("smc"), s.at("smc"), ctype, axes)
    elif ctype in ("asmc", "smcft"):
        _fail(s.at("smc"), f"required when controller.type is {ctype} (kappa, ki, kd, ...)")
    tbg = _parse_tbg(s.get("tbg", None), s.at("tbg"), axes, used=ctype == "smcft")
    return ControllerConfig(ctype, t_b_s, tau_limit, axes, pid, smc, tbg)


def _parse_differentiator(raw: Any, path: tuple, axes: tuple[str, ...]) -> DifferentiatorConfig:
    s = _Section(raw, path, ("type", "lambda1", "lambda2", "lipschitz", "init", "lowpass_tau_s"))
    dtype = _choice(s.get("type", _D_DIFF["type"]), s.at("type"), DIFFERENTIATOR_TYPES)
    lambda1 = _positive(s.get("lambda1", _D_DIFF["lambda1"]), s.at("lambda1"))
    lambda2 = _number(
        s.get("lambda2", _D_DIFF["lambda2"]),
        s.at("lambda2"),
        low=1.0,
        low_open=True,
        expected="a number > 1 (j1 must outrun a signal whose derivative is L-Lipschitz)",
    )
    lip = _positive_axes(
        s.get("lipschitz", _DEFAULT_LIPSCHITZ), s.at("lipschitz"), axes if dtype == "levant" else (),
        fill=_FILL_LIPSCHITZ, why="" if s.has("lipschitz") else _DEFAULT_NOTE,
    )
    init = _choice(s.get("init", _D_DIFF["init"]), s.at("init"), DIFFERENTIATOR_INITS)
    lp = _nonneg(s.get("lowpass_tau_s", _D_DIFF["lowpass_tau_s"]), s.at("lowpass_tau_s"))
    if lp > 0 and dtype != "euler":
        _fail(s.at("lowpass_tau_s"), f"only used by differentiator.type euler, not {dtype} (set it to 0)")
    return DifferentiatorConfig(dtype, lambda1, lambda2, lip, init, lp)


# Per trajectory type: (base key, in the axis's unit (m or deg -> rad), required).
# Keys in the axis's unit get a "_deg" suffix on angle axes.
_TRAJ_KEYS: dict[str, tuple[tuple[str, bool, bool], ...]] = {
    "constant": (("value", True, True),),
    "sinusoid": (("offset", True, True), ("amplitude", True, True), ("period_s", False, True), ("phase_deg", False, False)),
    "move": (("target", True, True), ("duration_s", False, True)),
    "waypoints": (("points", True, True),),
    "along_path": (("offset_deg", False, False),),
}


def _traj_yaml_key(base: str, scaled: bool, angle: bool) -> str:
    return f"{base}_deg" if (scaled and angle) else base


def _parse_trajectory_ref(raw: Any, path: tuple, axis: str, duration_s: float) -> TrajectoryRef:
    angle = axis in ANGLE_AXES
    if raw is None or not isinstance(raw, Mapping):
        _fail(path, f"expected a mapping with a type ({', '.join(TRAJECTORY_TYPES)}), got {_show(raw)}")
    if "type" not in raw:
        _fail(path + ("type",), f"required key is missing (one of {', '.join(TRAJECTORY_TYPES)})")
    ttype = _choice(raw["type"], path + ("type",), TRAJECTORY_TYPES)
    spec = _TRAJ_KEYS[ttype]
    allowed = ["type"] + [_traj_yaml_key(b, sc, angle) for b, sc, _ in spec]
    hints = {}
    for b, sc, _ in spec:
        if not sc:
            continue
        if angle:
            hints[b] = f"{axis} is an angle axis: write {b}_deg (degrees)"
        else:
            hints[f"{b}_deg"] = f"{axis} is a length axis: write {b} (metres)"
    s = _Section(raw, path, allowed, hints)
    unit = math.radians if angle else float

    def val(base: str, scaled: bool, check=None):
        key = _traj_yaml_key(base, scaled, angle)
        x = _number(s.get(key), s.at(key)) if check is None else check(s.get(key), s.at(key))
        return unit(x) if scaled else x

    if ttype == "along_path":
        if axis != "yaw":
            _fail(s.at("type"), "along_path is a heading: only trajectory.yaw can use it")
        return AlongPathRef(math.radians(_number(s.get("offset_deg", 0.0), s.at("offset_deg"))))
    if ttype == "constant":
        return ConstantRef(val("value", True))
    if ttype == "sinusoid":
        offset = val("offset", True)
        amplitude = val("amplitude", True, _nonneg)
        period = val("period_s", False, _positive)
        phase = math.radians(_number(s.get("phase_deg", 0.0), s.at("phase_deg")))
        return SinusoidRef(offset, amplitude, period, phase)
    if ttype == "move":
        target = val("target", True)
        dur = val("duration_s", False, _positive)
        if dur > duration_s:
            _fail(s.at("duration_s"), f"{_fmt(dur)} s is longer than mission.duration_s ({_fmt(duration_s)} s)")
        return MoveRef(target, dur)
    key = _traj_yaml_key("points", True, angle)
    pts_raw = s.get(key)
    unit_name = "deg" if angle else "m"
    if not isinstance(pts_raw, (list, tuple)):
        _fail(s.at(key), f"expected a list of [t_s, value_{unit_name}] pairs, got {_show(pts_raw)}")
    if len(pts_raw) < 2:
        _fail(s.at(key), "expected at least two [t_s, value] points (use type: constant for one value)")
    points: list[tuple[float, float]] = []
    for i, p in enumerate(pts_raw):
        pp = s.at(key) + (i,)
        if not isinstance(p, (list, tuple)) or len(p) != 2:
            _fail(pp, f"expected a [t_s, value_{unit_name}] pair, got {_show(p)}")
        t = _number(p[0], pp + (0,), low=0.0)
        v = _number(p[1], pp + (1,))
        if points and t <= points[-1][0]:
            _fail(pp + (0,), f"times must be strictly increasing, got {_show(p[0])} after {_fmt(points[-1][0])}")
        points.append((t, unit(v)))
    return WaypointsRef(tuple(points))


def _pair(value: Any, path: tuple) -> tuple[float, float]:
    if not isinstance(value, (list, tuple)) or len(value) != 2:
        _fail(path, f"expected [x_m, y_m], got {_show(value)}")
    return (_number(value[0], path + (0,)), _number(value[1], path + (1,)))


def _parse_plane(raw: Any, path: tuple) -> PlaneRef:
    if not isinstance(raw, Mapping) or "type" not in raw:
        _fail(path if not isinstance(raw, Mapping) else path + ("type",),
              f"expected a mapping with a type ({', '.join(PLANE_TYPES)}), got {_show(raw)}")
    ptype = _choice(raw["type"], path + ("type",), PLANE_TYPES)
    if ptype == "circle":
        s = _Section(raw, path, ("type", "center", "radius", "period_s", "clockwise", "start_deg"))
        return CircleRef(
            center=_pair(s.get("center", [0.0, 0.0]), s.at("center")),
            radius=_positive(s.get("radius"), s.at("radius")),
            period_s=_positive(s.get("period_s"), s.at("period_s")),
            clockwise=_boolean(s.get("clockwise", True), s.at("clockwise")),
            start_rad=math.radians(_number(s.get("start_deg", 0.0), s.at("start_deg"))),
        )
    s = _Section(raw, path, ("type", "origin", "length", "spacing", "legs", "speed_mps", "turn_s"))
    return LawnmowerRef(
        origin=_pair(s.get("origin", [0.0, 0.0]), s.at("origin")),
        length=_positive(s.get("length"), s.at("length")),
        spacing=_positive(s.get("spacing"), s.at("spacing")),
        legs=_integer(s.get("legs"), s.at("legs"), 1, 1000),
        speed_mps=_positive(s.get("speed_mps"), s.at("speed_mps")),
        turn_s=_positive(s.get("turn_s", 5.0), s.at("turn_s")),
    )


def _parse_trajectory(raw: Any, path: tuple, axes: tuple[str, ...], duration_s: float) -> TrajectoryConfig:
    s = _Section(raw, path, AXES + ("plane",))
    refs: dict[str, TrajectoryRef] = {}
    plane = None
    if s.has("plane"):
        if "x" not in axes or "y" not in axes:
            _fail(s.at("plane"), f"a plane path drives x and y: put both in controller.axes ({', '.join(axes)})")
        for a in ("x", "y"):
            if s.has(a):
                _fail(s.at(a), "give either trajectory.plane or trajectory.x / trajectory.y, not both")
        plane = _parse_plane(s.get("plane"), s.at("plane"))
    for a in AXES:
        if s.has(a):
            if a not in axes:
                _fail(
                    s.at(a),
                    f"axis {a} is not in controller.axes ({', '.join(axes)}): nothing would follow it",
                )
            refs[a] = _parse_trajectory_ref(s.get(a), s.at(a), a, duration_s)
    if isinstance(refs.get("yaw"), AlongPathRef) and plane is None:
        _fail(s.at("yaw"), "yaw along_path needs a trajectory.plane path to follow")
    for a in axes:
        if a not in refs and not (plane is not None and a in ("x", "y")):
            _fail(s.at(a), f"missing: {a} is in controller.axes, so it needs a trajectory")
    return TrajectoryConfig(**refs, plane=plane)


def _parse_mission(raw: Any, path: tuple) -> MissionConfig:
    s = _Section(raw, path, ("duration_s", "arm", "disarm_at_end", "depth_source"))
    return MissionConfig(
        duration_s=_positive(s.get("duration_s", _D_MISSION["duration_s"]), s.at("duration_s")),
        arm=_boolean(s.get("arm", _D_MISSION["arm"]), s.at("arm")),
        disarm_at_end=_boolean(s.get("disarm_at_end", _D_MISSION["disarm_at_end"]), s.at("disarm_at_end")),
        depth_source=_choice(s.get("depth_source", _D_MISSION["depth_source"]), s.at("depth_source"), DEPTH_SOURCES),
    )


def _parse_safety(raw: Any, path: tuple) -> SafetyConfig:
    s = _Section(
        raw, path, ("heartbeat_timeout_s", "depth_stale_s", "attitude_stale_s", "depth_frozen_s", "max_latency_s",
                    "min_depth_m", "max_depth_m")
    )
    out = {k: _positive(s.get(k, _D_SAFETY[k]), s.at(k)) for k in ("heartbeat_timeout_s", "depth_stale_s", "attitude_stale_s")}
    for k in ("depth_frozen_s", "max_latency_s"):
        out[k] = _positive(s.get(k, _D_SAFETY[k]), s.at(k), allow_inf=True)
    lo = _number(s.get("min_depth_m", _D_SAFETY["min_depth_m"]), s.at("min_depth_m"))
    hi = _number(s.get("max_depth_m", _D_SAFETY["max_depth_m"]), s.at("max_depth_m"))
    if lo >= hi:
        _fail(
            s.at("min_depth_m") if s.has("min_depth_m") else s.at("max_depth_m"),
            f"min_depth_m ({_fmt(lo)} m) must be less than max_depth_m ({_fmt(hi)} m)",
        )
    return SafetyConfig(min_depth_m=lo, max_depth_m=hi, **out)


def _parse_logging(raw: Any, path: tuple) -> LoggingConfig:
    s = _Section(raw, path, ("dir", "tlog"))
    return LoggingConfig(
        dir=_string(s.get("dir", _D_LOG["dir"]), s.at("dir")),
        tlog=_boolean(s.get("tlog", _D_LOG["tlog"]), s.at("tlog")),
    )


def _check_free_form(value: Any, path: tuple) -> None:
    if isinstance(value, Mapping):
        for k, v in value.items():
            if not isinstance(k, str):
                _fail(path, f"keys must be strings, got {_show(k)}")
            _check_free_form(v, path + (k,))
    elif isinstance(value, (list, tuple)):
        for i, v in enumerate(value):
            _check_free_form(v, path + (i,))
    elif value is not None and not isinstance(value, (bool, int, float, str)):
        _fail(path, f"expected a number, string, boolean, list or mapping, got {_show(value)}")


def _parse_sim(raw: Any, path: tuple) -> SimConfig:
    s = _Section(
        raw,
        path,
        (
            "seed", "initial_depth_m", "initial_yaw_deg", "battery_v", "floor_depth_m",
            "current_ned_mps", "current_sigma_mps", "depth_noise_m", "vehicle", "positioning",
        ),
        hints={"initial_yaw_rad": "write initial_yaw_deg (degrees)"},
    )
    seed = _integer(s.get("seed", _D_SIM["seed"]), s.at("seed"), 0)
    depth0 = _number(s.get("initial_depth_m", _D_SIM["initial_depth_m"]), s.at("initial_depth_m"))
    if s.has("initial_yaw_deg"):
        yaw0 = math.radians(_number(s.get("initial_yaw_deg"), s.at("initial_yaw_deg")))
    else:
        yaw0 = _D_SIM["initial_yaw_rad"]
    battery = _number(s.get("battery_v", _D_SIM["battery_v"]), s.at("battery_v"), low=BATTERY_RANGE_V[0], high=BATTERY_RANGE_V[1])
    floor = s.get("floor_depth_m", None)
    if floor is not None:
        floor = _number(floor, s.at("floor_depth_m"), low=0.0, low_open=True, expected="a positive number or null")
        if depth0 > floor:
            _fail(s.at("initial_depth_m"), f"{_fmt(depth0)} m is below sim.floor_depth_m ({_fmt(floor)} m)")
    cur = s.get("current_ned_mps", list(_D_SIM["current_ned_mps"]))
    if not isinstance(cur, (list, tuple)) or len(cur) != 3:
        _fail(s.at("current_ned_mps"), f"expected a list of 3 numbers [north, east, down] in m/s, got {_show(cur)}")
    current = tuple(_number(c, s.at("current_ned_mps") + (i,)) for i, c in enumerate(cur))
    sigma = _nonneg(s.get("current_sigma_mps", _D_SIM["current_sigma_mps"]), s.at("current_sigma_mps"))
    noise = _nonneg(s.get("depth_noise_m", _D_SIM["depth_noise_m"]), s.at("depth_noise_m"))
    vehicle = s.get("vehicle", None)
    if vehicle is None:
        vehicle = {}
    if not isinstance(vehicle, Mapping):
        _fail(s.at("vehicle"), f"expected a mapping of simulator vehicle parameters, got {_show(vehicle)}")
    _check_free_form(vehicle, s.at("vehicle"))
    positioning = _boolean(s.get("positioning", True), s.at("positioning"))
    return SimConfig(seed, depth0, yaw0, battery, floor, current, sigma, noise, FrozenDict(vehicle),  # type: ignore[arg-type]
                     positioning)


def _check_envelope(traj: TrajectoryConfig, safety: SafetyConfig, sim: SimConfig, dry_run: bool) -> None:
    lo, hi = safety.min_depth_m, safety.max_depth_m
    env = f"outside the safety envelope [{_fmt(lo)}, {_fmt(hi)}] m (safety.min_depth_m, safety.max_depth_m)"
    z = traj.z
    path = ("trajectory", "z")
    if isinstance(z, ConstantRef):
        if not lo <= z.value <= hi:
            _fail(path + ("value",), f"depth {_fmt(z.value)} m is {env}")
    elif isinstance(z, SinusoidRef):
        for extreme in (z.offset - z.amplitude, z.offset + z.amplitude):
            if not lo <= extreme <= hi:
                _fail(
                    path,
                    f"the sinusoid (offset {_fmt(z.offset)} m ± amplitude {_fmt(z.amplitude)} m) "
                    f"reaches {_fmt(extreme)} m, {env}",
                )
    elif isinstance(z, MoveRef):
        if not lo <= z.target <= hi:
            _fail(path + ("target",), f"depth {_fmt(z.target)} m is {env}")
    elif isinstance(z, WaypointsRef):
        for i, (_, v) in enumerate(z.points):
            if not lo <= v <= hi:
                _fail(path + ("points", i, 1), f"depth {_fmt(v)} m is {env}")
    # The sim section only matters for dry runs; there, starting outside the envelope
    # would stop the run at once.
    if dry_run and not lo <= sim.initial_depth_m <= hi:
        _fail(("sim", "initial_depth_m"), f"{_fmt(sim.initial_depth_m)} m is {env} (dry run)")


_TOP_KEYS = (
    "name", "description", "connection", "output", "loop", "controller", "differentiator",
    "trajectory", "mission", "safety", "logging", "sim", "fleet",
)

#: At most this many vehicles in one fleet section.
MAX_FLEET = 32


def _deep_merge(base: dict, over: Mapping) -> dict:
    """``base`` with ``over`` merged key by key (mappings recursively; anything else replaces)."""
    out = dict(base)
    for k, v in over.items():
        if isinstance(v, Mapping) and isinstance(out.get(k), Mapping):
            out[k] = _deep_merge(dict(out[k]), v)
        else:
            out[k] = v
    return out


def _parse_fleet(raw: Any, data: Mapping, source: str) -> tuple | None:
    """``fleet:`` — a list of per-vehicle overrides of this profile (e.g. its own ``sim``
    start, ``connection.url`` and ``connection.vehicle_sysid``). Each member must itself
    make a valid profile; errors name ``fleet[i]`` and the key."""
    if raw is None:
        return None
    if not isinstance(raw, list) or not raw:
        _fail(("fleet",), f"expected a non-empty list of per-vehicle overrides, got {_show(raw)}")
    if len(raw) > MAX_FLEET:
        _fail(("fleet",), f"at most {MAX_FLEET} vehicles, got {len(raw)}")
    base = {k: v for k, v in data.items() if k != "fleet"}
    members = []
    for i, member in enumerate(raw):
        if not isinstance(member, Mapping):
            _fail(("fleet", i), f"expected a mapping of profile keys to override, got {_show(member)}")
        if "fleet" in member:
            _fail(("fleet", i, "fleet"), "a fleet member cannot have a fleet of its own")
        try:
            _parse(_deep_merge(base, member), source)
        except _Invalid as err:
            raise _Invalid(("fleet", i) + tuple(err.path), err.problem) from None
        members.append(_freeze(_thaw(member)))
    return tuple(members)


def _default_name(source: str) -> str:
    stem = Path(source).stem if source else ""
    stem = stem.strip("<>") or "profile"
    return stem


def _parse(data: Any, source: str) -> Profile:
    if not isinstance(data, Mapping):
        _fail((), f"the top level must be a mapping of profile keys, got {_show(data)}")
    top = _Section(data, (), _TOP_KEYS)
    name = top.get("name", None)
    if name is None and not top.has("name"):
        name = _default_name(source)
    else:
        name = _string(name, ("name",))
        if any(c in name for c in "/\\") or any(ord(c) < 32 for c in name):
            _fail(("name",), f"expected a name without slashes or control characters, got {_show(name)}")
    description = _string(top.get("description", ""), ("description",), nonempty=False)
    # Order matters only for cross-checks: mission and loop first (t_b_s needs them),
    # controller before the sections whose checks depend on controller.axes.
    connection = _parse_connection(top.get("connection", None), ("connection",))
    output = _parse_output(top.get("output", None), ("output",))
    loop = _parse_loop(top.get("loop", None), ("loop",))
    mission = _parse_mission(top.get("mission", None), ("mission",))
    if top.get("controller", None) is None:
        _fail(("controller",), f"required section is missing (controller.type: one of {', '.join(CONTROLLER_TYPES)})")
    controller = _parse_controller(top.get("controller"), ("controller",), mission.duration_s, loop.rate_hz)
    differentiator = _parse_differentiator(top.get("differentiator", None), ("differentiator",), controller.axes)
    trajectory = _parse_trajectory(top.get("trajectory", None), ("trajectory",), controller.axes, mission.duration_s)
    safety = _parse_safety(top.get("safety", None), ("safety",))
    logging_ = _parse_logging(top.get("logging", None), ("logging",))
    sim = _parse_sim(top.get("sim", None), ("sim",))
    _check_envelope(trajectory, safety, sim, dry_run=connection.url == "sitl")
    fleet = _parse_fleet(top.get("fleet", None), data, source)
    return Profile(
        name=name,
        description=description,
        connection=connection,
        output=output,
        loop=loop,
        controller=controller,
        differentiator=differentiator,
        trajectory=trajectory,
        mission=mission,
        safety=safety,
        logging=logging_,
        sim=sim,
        fleet=fleet,
        source=source,
    )


def parse_profile(data: dict, source: str = "<profile>") -> Profile:
    """Validate profile data (as loaded from YAML) into a :class:`Profile`.

    Parameters
    ----------
    data : dict
        The profile as plain data (mappings, lists, numbers, strings, booleans, None).
    source : str
        Name used in error messages and as the default ``name`` (its stem).

    Returns
    -------
    Profile

    Raises
    ------
    ProfileError
        On any unknown key, bad value or contradiction; one-line message
        ``"<source>: <key.path>: <what was expected>, got <value>"``.
    """
    try:
        return _parse(data, source)
    except _Invalid as err:
        raise ProfileError(source, _format_path(err.path) or None, err.problem) from None


# --------------------------------------------------------------------------------------
# YAML loading (line numbers, duplicate keys, YAML 1.2 floats)
# --------------------------------------------------------------------------------------

_MAX_FILE_BYTES = 1_000_000
_MAX_NODES = 100_000


class _Loader(yaml.SafeLoader):
    """SafeLoader that also reads YAML 1.2 floats such as ``1e-3`` (PyYAML reads a string)."""


_Loader.add_implicit_resolver(
    "tag:yaml.org,2002:float",
    re.compile(r"^[-+]?(?:[0-9][0-9_]*(?:\.[0-9_]*)?|\.[0-9_]+)[eE][-+]?[0-9]+$"),
    list("-+0123456789."),
)

_MERGE_TAG = "tag:yaml.org,2002:merge"


class _YAMLProblem(Exception):
    def __init__(self, problem: str, line: int | None, path: tuple | None = None) -> None:
        super().__init__(problem)
        self.problem, self.line, self.path = problem, line, path


def _line(node_or_mark: Any) -> int | None:
    mark = getattr(node_or_mark, "start_mark", node_or_mark)
    return None if mark is None else mark.line + 1


class _Builder:
    """Builds plain data from a composed YAML node tree, recording each key's line."""

    def __init__(self) -> None:
        self.lines: dict[tuple, int] = {}
        self.constructor = _Loader("")
        self.count = 0
        self.stack: set[int] = set()

    def build(self, node: yaml.Node, path: tuple) -> Any:
        self.count += 1
        if self.count > _MAX_NODES:
            raise _YAMLProblem(f"too many YAML nodes (more than {_MAX_NODES}; alias bomb?)", _line(node))
        if id(node) in self.stack:
            raise _YAMLProblem("recursive YAML alias", _line(node), path)
        if isinstance(node, yaml.ScalarNode):
            try:
                return self.constructor.construct_object(node, deep=True)
            except yaml.YAMLError as err:
                raise _YAMLProblem(_yaml_problem_text(err), _line(node), path) from None
        if node.tag not in ("tag:yaml.org,2002:map", "tag:yaml.org,2002:seq"):
            raise _YAMLProblem(f"invalid YAML: unsupported tag {node.tag}", _line(node), path)
        self.stack.add(id(node))
        try:
            if isinstance(node, yaml.SequenceNode):
                return [self.build(item, path + (i,)) for i, item in enumerate(node.value)]
            return self._mapping(node, path)
        finally:
            self.stack.discard(id(node))

    def _mapping(self, node: yaml.MappingNode, path: tuple) -> dict:
        out: dict = {}
        first_line: dict = {}
        merged: dict = {}
        for key_node, value_node in node.value:
            if key_node.tag == _MERGE_TAG:
                sources = value_node.value if isinstance(value_node, yaml.SequenceNode) else [value_node]
                for src in sources:
                    value = self.build(src, path)
                    if not isinstance(value, dict):
                        raise _YAMLProblem("a merge key (<<) needs a mapping", _line(src), path)
                    for k, v in value.items():
                        merged.setdefault(k, v)
                continue
            if not isinstance(key_node, yaml.ScalarNode):
                raise _YAMLProblem("mapping keys must be plain strings", _line(key_node), path or None)
            key = self.build(key_node, path)
            if isinstance(key, (list, dict)):
                raise _YAMLProblem("mapping keys must be plain strings", _line(key_node), path or None)
            line = _line(key_node)
            if key in out:
                raise _YAMLProblem(
                    f"duplicate key (first at line {first_line[key]})",
                    line,
                    path + (key,),
                )
            first_line[key] = line
            if line is not None:
                self.lines[path + (key,)] = line
            out[key] = self.build(value_node, path + (key,))
        for k, v in merged.items():
            out.setdefault(k, v)  # explicit keys win over merged ones, as in YAML's merge
        return out


def _yaml_problem_text(err: yaml.YAMLError) -> str:
    problem = getattr(err, "problem", None) or str(err)
    context = getattr(err, "context", None)
    text = f"{context}, {problem}" if context else problem
    return f"invalid YAML: {_one_line(text)}"


def _read_yaml(raw: bytes, file: str) -> tuple[Any, dict[tuple, int]]:
    """Bytes -> (plain data, {key path: line}); raises ProfileError on malformed input."""
    if len(raw) > _MAX_FILE_BYTES:
        raise ProfileError(file, None, f"file is too large for a profile ({len(raw)} bytes)", line=1)
    nul = raw.find(b"\x00")
    if nul >= 0:
        line = raw.count(b"\n", 0, nul) + 1
        raise ProfileError(file, None, "binary file, not YAML text (NUL byte)", line=line)
    try:
        text = raw.decode("utf-8-sig")
    except UnicodeDecodeError as err:
        line = raw.count(b"\n", 0, err.start) + 1
        raise ProfileError(file, None, f"not UTF-8 text (invalid byte 0x{raw[err.start]:02x}); binary file?", line=line) from None
    try:
        node = yaml.compose(text, Loader=_Loader)
    except yaml.MarkedYAMLError as err:
        mark = err.problem_mark or err.context_mark
        raise ProfileError(file, None, _yaml_problem_text(err), line=_line(mark)) from None
    except yaml.YAMLError as err:
        raise ProfileError(file, None, _yaml_problem_text(err), line=1) from None
    if node is None:
        raise ProfileError(file, None, "empty profile (expected a mapping of profile keys)", line=1)
    if not isinstance(node, yaml.MappingNode):
        kind = "a list" if isinstance(node, yaml.SequenceNode) else "a single value"
        raise ProfileError(
            file, None, f"the top level must be a mapping of profile keys, got {kind}", line=_line(node)
        )
    builder = _Builder()
    try:
        data = builder.build(node, ())
    except _YAMLProblem as err:
        raise ProfileError(file, _format_path(err.path or ()) or None, err.problem, line=err.line) from None
    return data, builder.lines


def _split_override_key(key: Any) -> tuple[str, ...]:
    if not isinstance(key, str) or not key or any(not part for part in key.split(".")):
        raise ValueError(f"override keys must be dotted key paths like 'controller.t_b_s', got {key!r}")
    return tuple(key.split("."))


def _apply_overrides(data: dict, overrides: Mapping, file: str) -> set[tuple]:
    """Merge overrides into ``data`` in place; returns the key paths they set."""
    touched: set[tuple] = set()

    def put(target: dict, path: tuple, value: Any) -> None:
        node = target
        for i, part in enumerate(path[:-1]):
            child = node.get(part)
            if child is None:
                child = node[part] = {}
            if not isinstance(child, dict):
                raise ProfileError(
                    file,
                    _format_path(path[: i + 1]),
                    f"cannot apply override {_format_path(path)}: "
                    f"{_format_path(path[: i + 1])} is {_show(child)}, not a mapping",
                    note="from overrides",
                )
            node = child
        if isinstance(value, Mapping):
            existing = node.get(path[-1])
            if not isinstance(existing, dict):
                existing = node[path[-1]] = {}
            for k, v in value.items():
                put(target, path + _split_override_key(k), v)
            touched.add(path)
        else:
            node[path[-1]] = list(value) if isinstance(value, tuple) else value
            touched.add(path)

    for key, value in overrides.items():
        try:
            path = _split_override_key(key)
        except ValueError as err:
            raise ProfileError(file, None, str(err), note="from overrides") from None
        put(data, path, value)
    return touched


def load_profile(path: str | Path, overrides: dict | None = None) -> Profile:
    """Read, validate and freeze a YAML mission profile.

    Parameters
    ----------
    path : str or Path
        The profile file; its name appears in every error message as given.
    overrides : dict, optional
        Values to set before validation, as nested mappings and/or dotted key paths
        (``{"controller.t_b_s": 3.0, "loop": {"rate_hz": 50}}``). Values are the same
        kinds YAML gives (degrees on ``_deg`` keys). A mapping value is merged key by key
        into the file's mapping; any other value replaces. Errors caused by an override
        say "(from overrides)" instead of a line number.

    Returns
    -------
    Profile

    Raises
    ------
    ProfileError
        Unreadable file, malformed YAML (with the line number), unknown key, bad value or
        contradiction. The message is one line: ``"<file>: <key.path>: <problem>"``.
    """
    file = str(path)
    try:
        raw = Path(path).read_bytes()
    except OSError as err:
        raise ProfileError(file, None, f"cannot read the file: {err.strerror or err}") from None
    data, lines = _read_yaml(raw, file)
    touched: set[tuple] = set()
    if overrides:
        touched = _apply_overrides(data, overrides, file)
    try:
        return _parse(data, file)
    except _Invalid as err:
        overridden = any(
            err.path[: len(t)] == t or t[: len(err.path)] == err.path for t in touched if err.path
        )
        line = None
        if not overridden:
            p = err.path
            while p and p not in lines:
                p = p[:-1]
            line = lines.get(p)
        raise ProfileError(
            file,
            _format_path(err.path) or None,
            err.problem,
            line=line,
            note="from overrides" if overridden else None,
        ) from None


def parse_overrides(items: Iterable[str]) -> dict:
    """``["controller.t_b_s=3", "loop.rate_hz=50"]`` -> ``{"controller.t_b_s": 3, ...}``.

    Each value is read as a YAML scalar or flow collection (``3`` is an int, ``sat`` a
    string, ``{z: 1}`` a mapping, ``null`` None).

    Raises
    ------
    ValueError
        For an item without ``=`` or with an unreadable value.
    """
    out: dict = {}
    for item in items:
        key, sep, text = str(item).partition("=")
        key = key.strip()
        if not sep or not key:
            raise ValueError(f"expected KEY=VALUE (e.g. controller.t_b_s=3), got {item!r}")
        _split_override_key(key)
        try:
            value = yaml.load(text, Loader=_Loader) if text.strip() else None
        except yaml.YAMLError as err:
            raise ValueError(f"{key}: cannot read value {text!r}: {_yaml_problem_text(err)}") from None
        out[key] = value
    return out


# --------------------------------------------------------------------------------------
# Back to plain data (the "profile as run")
# --------------------------------------------------------------------------------------


def _deg(rad: float) -> float:
    """Degrees that convert back to exactly ``rad`` when possible (exact round trips)."""
    d = math.degrees(rad)
    if not math.isfinite(d):
        return d
    # Prefer the shortest decimal that maps back exactly (30.0 rather than 29.999999999999996).
    for digits in range(0, 16):
        r = round(d, digits)
        if math.radians(r) == rad:
            return r
    candidates = [d]
    lo = hi = d
    for _ in range(8):
        lo, hi = math.nextafter(lo, -math.inf), math.nextafter(hi, math.inf)
        candidates += [lo, hi]
    for c in candidates:
        if math.radians(c) == rad:
            return c
    return d


def _axis_value_to_yaml(vec: Vec6) -> Any:
    if all(v == vec[0] for v in vec):
        return vec[0]
    return {a: v for a, v in zip(AXES, vec) if v != 0.0}


def _ref_to_dict(ref: TrajectoryRef, axis: str) -> dict:
    angle = axis in ANGLE_AXES
    conv = _deg if angle else (lambda x: x)
    suffix = "_deg" if angle else ""
    if isinstance(ref, ConstantRef):
        return {"type": "constant", f"value{suffix}": conv(ref.value)}
    if isinstance(ref, SinusoidRef):
        return {
            "type": "sinusoid",
            f"offset{suffix}": conv(ref.offset),
            f"amplitude{suffix}": conv(ref.amplitude),
            "period_s": ref.period_s,
            "phase_deg": _deg(ref.phase_rad),
        }
    if isinstance(ref, MoveRef):
        return {"type": "move", f"target{suffix}": conv(ref.target), "duration_s": ref.duration_s}
    if isinstance(ref, AlongPathRef):
        return {"type": "along_path", "offset_deg": _deg(ref.offset_rad)}
    return {"type": "waypoints", f"points{suffix}": [[t, conv(v)] for t, v in ref.points]}


def _plane_to_dict(ref: PlaneRef) -> dict:
    if isinstance(ref, CircleRef):
        return {"type": "circle", "center": list(ref.center), "radius": ref.radius, "period_s": ref.period_s,
                "clockwise": ref.clockwise, "start_deg": _deg(ref.start_rad)}
    return {"type": "lawnmower", "origin": list(ref.origin), "length": ref.length, "spacing": ref.spacing,
            "legs": ref.legs, "speed_mps": ref.speed_mps, "turn_s": ref.turn_s}


def profile_to_dict(p: Profile) -> dict:
    """Plain data for a profile, every value explicit; ``parse_profile`` of it equals ``p``.

    Used to save the "profile as run" next to a run's logs. Angles go back to degrees on
    ``_deg`` keys; per-axis values are written as one number when all six are equal and
    as a mapping of the non-zero axes otherwise.
    """
    c = p.controller
    controller: dict[str, Any] = {
        "type": c.type,
        "axes": list(c.axes),
        "tau_limit": _axis_value_to_yaml(c.tau_limit),
    }
    if c.t_b_s is not None:
        controller["t_b_s"] = c.t_b_s
    if c.pid is not None:
        controller["pid"] = {k: _axis_value_to_yaml(getattr(c.pid, k)) for k in ("kp", "ki", "kd")}
    if c.smc is not None:
        smc: dict[str, Any] = {}
        if c.smc.alpha is not None:
            smc["alpha"] = _axis_value_to_yaml(c.smc.alpha)
        smc["kappa"] = _axis_value_to_yaml(c.smc.kappa)
        smc["ki"] = _axis_value_to_yaml(c.smc.ki)
        smc["kd"] = _axis_value_to_yaml(c.smc.kd)
        smc["switching"] = c.smc.switching
        if c.smc.boundary is not None:
            smc["boundary"] = _axis_value_to_yaml(c.smc.boundary)
        controller["smc"] = smc
    controller["tbg"] = {
        "alpha0": c.tbg.alpha0,
        "delta": c.tbg.delta,
        "alpha_c": _axis_value_to_yaml(c.tbg.alpha_c),
    }
    d = p.differentiator
    differentiator = {
        "type": d.type,
        "lambda1": d.lambda1,
        "lambda2": d.lambda2,
        "lipschitz": _axis_value_to_yaml(d.lipschitz),
        "init": d.init,
        "lowpass_tau_s": d.lowpass_tau_s,
    }
    sim = p.sim
    return {
        "name": p.name,
        "description": p.description,
        "connection": {
            "url": p.connection.url,
            "gcs_sysid": p.connection.gcs_sysid,
            "gcs_compid": p.connection.gcs_compid,
            "vehicle_sysid": p.connection.vehicle_sysid,
            "heartbeat_timeout_s": p.connection.heartbeat_timeout_s,
        },
        "output": {"mode": p.output.mode, "max_thrust_fraction": p.output.max_thrust_fraction},
        "loop": {"rate_hz": p.loop.rate_hz},
        "controller": controller,
        "differentiator": differentiator,
        "trajectory": {**{a: _ref_to_dict(ref, a) for a, ref in p.trajectory.items()},
                       **({"plane": _plane_to_dict(p.trajectory.plane)} if p.trajectory.plane else {})},
        "mission": {
            "duration_s": p.mission.duration_s,
            "arm": p.mission.arm,
            "disarm_at_end": p.mission.disarm_at_end,
            "depth_source": p.mission.depth_source,
        },
        "safety": {
            "heartbeat_timeout_s": p.safety.heartbeat_timeout_s,
            "depth_stale_s": p.safety.depth_stale_s,
            "attitude_stale_s": p.safety.attitude_stale_s,
            "depth_frozen_s": p.safety.depth_frozen_s,
            "max_latency_s": p.safety.max_latency_s,
            "min_depth_m": p.safety.min_depth_m,
            "max_depth_m": p.safety.max_depth_m,
        },
        "logging": {"dir": p.logging.dir, "tlog": p.logging.tlog},
        "sim": {
            "seed": sim.seed,
            "initial_depth_m": sim.initial_depth_m,
            "initial_yaw_deg": _deg(sim.initial_yaw_rad),
            "battery_v": sim.battery_v,
            "floor_depth_m": sim.floor_depth_m,
            "current_ned_mps": list(sim.current_ned_mps),
            "current_sigma_mps": sim.current_sigma_mps,
            "depth_noise_m": sim.depth_noise_m,
            "vehicle": sim.vehicle.to_dict(),
            "positioning": sim.positioning,
        },
        **({"fleet": [_thaw(m) for m in p.fleet]} if p.fleet else {}),
    }


def fleet_members(p: Profile) -> list[Profile]:
    """The profiles of a fleet section's vehicles (just ``[p]`` when it has none)."""
    if not p.fleet:
        return [p]
    base = {k: v for k, v in profile_to_dict(p).items() if k != "fleet"}
    return [parse_profile(_deep_merge(base, _thaw(m)), p.source) for m in p.fleet]


def dump_profile(p: Profile) -> str:
    """YAML text of :func:`profile_to_dict` (key order kept), for saving a profile as run."""
    return yaml.safe_dump(profile_to_dict(p), sort_keys=False, default_flow_style=None, allow_unicode=True)
