"""The profile's value types and sections: frozen pydantic dataclasses (units and equations in
each docstring) whose errors read like ours.

pydantic checks types and bounds (strict: no bool for a number); :func:`expect` words a failure
and the cross-field checks call :func:`fail`: one :class:`PydanticCustomError` of type
``"profile"``, the whole problem as message ("expected a positive number, got -3") and the key
path below the checked value (an axis, an index) in ``ctx["at"]``. YAML input is validated with
``context={"yaml": True, ...}``: only then are ``_deg`` keys read as degrees, unknown keys
rejected with a hint and the controller's axes used for per-axis checks; constructing a class
in Python checks each value alone. Validation order is field order; cross-section facts (driven
axes, mission duration, loop rate) are put in the context by the field that owns them. In YAML
the trajectory's angle-axis values are written in degrees (``offset_deg``), checked as written,
then converted, so an error shows the number the user wrote.
"""

from __future__ import annotations

import dataclasses
import difflib
import math
from collections.abc import Callable, Iterable, Iterator, Mapping
from pathlib import Path
from typing import Annotated, Any, ClassVar, Literal, NoReturn, Self, get_args

from pydantic import (
    AfterValidator,
    BeforeValidator,
    ConfigDict,
    Field,
    PlainSerializer,
    TypeAdapter,
    ValidationError,
    ValidationInfo,
    ValidatorFunctionWrapHandler,
    WrapValidator,
    field_validator,
    model_validator,
)
from pydantic.dataclasses import dataclass
from pydantic_core import ArgsKwargs, PydanticCustomError

from gcs.control import DOF as AXES
from gcs.link.endpoint import Endpoint, parse_endpoint
from sitl.params import BatteryVoltage, NonNegative, PositiveOrNone, Vec3, VehicleParams

LENGTH_AXES, ANGLE_AXES = AXES[:3], AXES[3:]

Vec6 = tuple[float, float, float, float, float, float]
KeyPath = tuple[str | int, ...]
CONFIG = ConfigDict(extra="forbid", arbitrary_types_allowed=True)  # FrozenDict in Profile.fleet
DEFAULT_NOTE = " (the default covers z, roll and yaw only)"


def show(value: Any) -> str:
    """A short, one-line, YAML-flavoured rendering of a value for error messages."""
    if value is None or isinstance(value, bool):
        return {None: "null", True: "true", False: "false"}[value]
    if isinstance(value, float) and not math.isfinite(value):
        return ".nan" if math.isnan(value) else (".inf" if value > 0 else "-.inf")
    if isinstance(value, (int, float)):
        return repr(value)
    if isinstance(value, str):
        text = repr(value)
        return text if len(text) <= 50 else text[:47] + "...'"
    if isinstance(value, Mapping):
        return "a mapping"
    if isinstance(value, (list, tuple)):
        return f"a list of {len(value)} item{'' if len(value) == 1 else 's'}"
    text = f"{value!r} ({type(value).__name__})"
    return text if len(text) <= 60 else text[:57] + "..."


def fmt(x: float) -> str:
    return f"{x:g}"


def fail(problem: str, *at: str | int) -> NoReturn:
    """Raise the profile's one error: ``problem`` at ``at`` below the value being checked."""
    raise PydanticCustomError("profile", "{problem}", {"problem": problem, "at": at})


def did_you_mean(word: object, choices: Iterable[str]) -> str:
    close = difflib.get_close_matches(str(word), list(choices), n=1, cutoff=0.6)
    return f"; did you mean {close[0]!r}?" if close else ""


def yaml_mode(info: ValidationInfo) -> bool:
    return isinstance(info.context, dict) and bool(info.context.get("yaml"))


def ctx(info: ValidationInfo) -> dict[str, Any]:
    """The validation context (cross-field facts: controller axes, mission duration)."""
    return info.context if isinstance(info.context, dict) else {}


# --- scalars ---------------------------------------------------------------------------


def expect(what: str) -> WrapValidator:
    """pydantic's check of the type under it (strict: no bool for a number, no str for a bool),
    a failure worded "expected <what>, got <value>" unless all are worded already (items')."""

    def wrap(value: Any, handler: ValidatorFunctionWrapHandler) -> Any:
        try:
            return handler(value)
        except ValidationError as err:
            if all(e["type"] == "profile" for e in err.errors()):
                raise
            fail(f"expected {what}, got {show(value)}")

    return WrapValidator(wrap)


def _nonempty(value: str) -> str:
    if not value.strip():
        fail("expected a non-empty string")
    return value


def not_one_of(value: Any, options: Iterable[str]) -> str:
    """The problem of a ``value`` that is not one of ``options`` (with a did-you-mean)."""
    hint = did_you_mean(value, options) if isinstance(value, str) else ""
    return f"expected one of {', '.join(options)}, got {show(value)}{hint}"


def pick(value: Any, options: tuple[str, ...], *at: str | int) -> str:
    """``value`` if it is one of ``options``, else the error."""
    if not isinstance(value, str) or value not in options:
        fail(not_one_of(value, options), *at)
    return value


STRICT = Field(strict=True)
Real = Annotated[float, STRICT, Field(allow_inf_nan=False), expect("a number")]
Positive = Annotated[float, STRICT, Field(gt=0, allow_inf_nan=False), expect("a positive number")]
PositiveInf = Annotated[float, STRICT, Field(gt=0), expect("a positive number")]
NonNeg = Annotated[float, STRICT, Field(ge=0, allow_inf_nan=False), expect("a number >= 0")]
SysId = Annotated[int, STRICT, Field(ge=1, le=255), expect("an integer in 1..255")]
Flag = Annotated[bool, STRICT, expect("true or false")]
Text = Annotated[str, STRICT, expect("a string")]
NonEmpty = Annotated[Text, AfterValidator(_nonempty)]
XY = Annotated[tuple[Real, Real], expect("[x_m, y_m]")]


# --- per-axis values ---------------------------------------------------------------------


class Default(dict[str, float]):
    """A per-axis default as written (``{z: 80, roll: 10, yaw: 10}``), inserted for an absent
    key so that it is checked against ``controller.axes`` like a written value."""


def vec(values: Mapping[str, float], fill: float = 0.0) -> Vec6:
    """Per-axis tuple from {axis: value}, the others ``fill`` (DOF order)."""
    a = [float(values.get(name, fill)) for name in AXES]
    return (a[0], a[1], a[2], a[3], a[4], a[5])


def _axis_yaml(v: Vec6) -> Any:
    """Back to YAML: one number when all six are equal, else the non-zero axes."""
    return v[0] if all(x == v[0] for x in v) else {a: x for a, x in zip(AXES, v, strict=True) if x != 0.0}


def per_axis(positive: bool, fill: float = 0.0, allow_inf: bool = False, why: str = "",
             needs: Callable[[dict[str, Any]], bool] = lambda c: True) -> BeforeValidator:
    """A number (all axes) or {axis: number} -> 6-tuple in DOF order.

    ``positive=False`` (gains): each >= 0, missing axes 0, stored 0 on the undriven axes;
    ``needs(context)`` says whether the driven axes must be > 0. ``positive=True``
    (limits, rates, widths): each > 0, every driven axis given when ``needs(context)``,
    the others ``fill``. A 6-sequence is accepted from Python only.
    """
    what = f"{'a positive number' if positive else 'a number >= 0'} or a mapping of axis name to number " \
           f"({', '.join(AXES)})"

    scalar = TypeAdapter(PositiveInf if allow_inf else Positive if positive else NonNeg)

    def one(v: Any, at: KeyPath) -> float:
        try:
            return float(scalar.validate_python(v))
        except ValidationError as err:
            fail(err.errors()[0]["msg"], *at)

    def check(value: Any, info: ValidationInfo) -> Vec6:
        note = DEFAULT_NOTE if isinstance(value, Default) else ""
        if isinstance(value, (list, tuple)) and len(value) == 6 and not yaml_mode(info):
            return vec({a: one(v, (i,)) for i, (a, v) in enumerate(zip(AXES, value, strict=True))})
        if isinstance(value, Mapping):
            for key in value:
                if key not in AXES:
                    fail(f"unknown axis {show(key)} (expected one of: {', '.join(AXES)}){did_you_mean(key, AXES)}",
                         *((key,) if isinstance(key, str) else ()))
            given = {a: one(value[a], (a,)) for a in value}
        elif isinstance(value, bool) or not isinstance(value, (int, float)):
            fail(f"expected {what}, got {show(value)}")
        else:
            given = dict.fromkeys(AXES, one(value, ()))
        axes: tuple[str, ...] | None = ctx(info).get("axes")
        if axes is None:
            return vec(given, fill)
        for a in axes if needs(ctx(info)) else ():
            if a not in given:
                extra = "" if positive else " (missing axes are 0)"
                fail(f"missing: {a} is in controller.axes, so it needs a positive value{extra}{why}{note}", a)
            if not given[a] > 0:
                at = (a,) if isinstance(value, Mapping) else ()
                shown = value[a] if isinstance(value, Mapping) else value
                fail(f"expected a positive number on controlled axis {a}, got {show(shown)}{why}", *at)
        return vec(given, fill) if positive else vec({a: v for a, v in given.items() if a in axes})

    return BeforeValidator(check)


AXIS_YAML = PlainSerializer(_axis_yaml)


# --- the base of every section; fleet overrides ----------------------------------------------


def yaml_key(key: str, kind: str | None = None, angle: bool = False) -> str:
    """A stored key as YAML writes it: ``*_rad`` as ``*_deg``, and on an angle axis a
    reference's values (:data:`UNIT_KEYS` of its ``kind``) with ``_deg`` too."""
    if key.endswith("_rad"):
        return key[:-4] + "_deg"
    return key + "_deg" if angle and key in UNIT_KEYS.get(str(kind), ()) else key


class Section:
    """Base of every profile section: in YAML mode a null section is empty, anything but a
    mapping is refused, unknown keys get the list of known ones (or a hint), ``*_deg`` keys
    become ``*_rad`` fields in radians, and :attr:`yaml_defaults` stand in for absent keys."""

    yaml_hints: ClassVar[dict[str, str]] = {}
    yaml_defaults: ClassVar[dict[str, Default]] = {}

    @classmethod
    def yaml_keys(cls) -> list[str]:
        names = [n for n in getattr(cls, "__dataclass_fields__", {}) if n != "source" and not n.startswith("yaml_")]
        return [yaml_key(n) for n in names]

    @model_validator(mode="before")
    @classmethod
    def _from_yaml(cls, data: Any, info: ValidationInfo) -> Any:
        if not yaml_mode(info) or isinstance(data, (cls, ArgsKwargs)):
            return data
        if data is None:
            data = {}
        if not isinstance(data, Mapping):
            fail(f"expected a mapping, got {show(data)}")
        keys = cls.yaml_keys()
        ctx(info)["keys"] = tuple(data)  # as written, for the section's own after-checks
        out: dict[str, Any] = {}
        for key, value in data.items():
            if not isinstance(key, str):
                fail(f"keys must be strings, got {show(key)}", str(key))
            if key not in keys:
                hint = f"; {cls.yaml_hints[key]}" if key in cls.yaml_hints else did_you_mean(key, keys)
                fail(f"unknown key (expected one of: {', '.join(keys)}){hint}", key)
            if key.endswith("_deg") and key not in getattr(cls, "__dataclass_fields__", {}):
                ok = isinstance(value, (int, float)) and not isinstance(value, bool)
                out[key[:-4] + "_rad"] = math.radians(value) if ok else value
            else:
                out[key] = value
        for key, default in cls.yaml_defaults.items():
            out.setdefault(key, default)
        return out


class FrozenDict(Mapping[str, Any]):
    """An immutable, hashable, picklable mapping (nested values frozen too): a fleet member's
    free-form overrides. :meth:`to_dict` gives back plain dicts and lists."""

    __slots__ = ("_data",)
    _data: dict[str, Any]

    def __init__(self, data: Mapping[str, Any] | None = None) -> None:
        object.__setattr__(self, "_data", {k: freeze(v) for k, v in (data or {}).items()})

    def __getitem__(self, key: str) -> Any:
        return self._data[key]

    def __iter__(self) -> Iterator[str]:
        return iter(self._data)

    def __len__(self) -> int:
        return len(self._data)

    def __hash__(self) -> int:
        return hash(frozenset(self._data.items()))

    def __repr__(self) -> str:
        return f"FrozenDict({self._data!r})"

    def to_dict(self) -> dict[str, Any]:
        """Plain, mutable deep copy (dicts and lists)."""
        return {k: thaw(v) for k, v in self._data.items()}


def freeze(value: Any) -> Any:
    if isinstance(value, Mapping):
        return value if isinstance(value, FrozenDict) else FrozenDict(value)
    if isinstance(value, (list, tuple)):
        return tuple(freeze(v) for v in value)
    return value


def thaw(value: Any) -> Any:
    """Plain data: mappings to dicts, tuples to lists (what ``yaml.safe_dump`` writes)."""
    if isinstance(value, Mapping):
        return {k: thaw(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [thaw(v) for v in value]
    return value


# --- sections ----------------------------------------------------------------------------

ControllerType = Literal["pid", "asmc", "smcft"]
DepthSource = Literal["scaled_pressure2", "scaled_pressure", "global_position_int", "vfr_hud", "local_position_ned"]
CONTROLLER_TYPES: tuple[str, ...] = get_args(ControllerType)
DEPTH_SOURCES: tuple[str, ...] = get_args(DepthSource)
MAX_LOOP_RATE_HZ = 100.0
"""Above this the MAVLink link cannot carry the commands (one MANUAL_CONTROL per tick)."""

def remember(key: str) -> AfterValidator:
    """Put the validated value in the context under ``key`` for the checks that follow (with
    :data:`CHECK_DEFAULT` so that the fact is there when the key is absent too)."""

    def keep(value: Any, info: ValidationInfo) -> Any:
        ctx(info)[key] = value
        return value

    return AfterValidator(keep)


CHECK_DEFAULT = Field(validate_default=True)


Gain = Annotated[Vec6, per_axis(False, needs=lambda c: False), AXIS_YAML]
DrivenGain = Annotated[Vec6, per_axis(False), AXIS_YAML]


@dataclass(frozen=True, config=CONFIG)
class ConnectionConfig(Section):
    """``connection:`` — ``url`` (``sitl``, ``udpin:HOST:PORT``, ``udpout:HOST:PORT``,
    ``tcp:HOST:PORT``, ``serial:PATH[:BAUD]``), our ``gcs_sysid`` 1..255 / ``gcs_compid``
    0..255, ``vehicle_sysid`` 1..255 or None (first submarine heartbeat), and
    ``heartbeat_timeout_s`` (s) to wait for the first heartbeat."""

    url: str = "sitl"
    gcs_sysid: SysId = 255
    gcs_compid: Annotated[int, STRICT, Field(ge=0, le=255), expect("an integer in 0..255")] = 190
    vehicle_sysid: SysId | None = None
    heartbeat_timeout_s: Positive = 5.0

    @field_validator("url", mode="before")
    @classmethod
    def _url(cls, value: Any) -> str:
        try:
            parse_endpoint(value)
        except ValueError as err:
            fail(str(err))
        return str(value)

    @model_validator(mode="after")
    def _distinct_ids(self) -> Self:
        if self.vehicle_sysid is not None and self.vehicle_sysid == self.gcs_sysid:
            fail(f"equals connection.gcs_sysid ({self.gcs_sysid}); the GCS and the vehicle need distinct system ids",
                 "vehicle_sysid")
        return self

    @property
    def endpoint(self) -> Endpoint:
        """The parsed :attr:`url`."""
        return parse_endpoint(self.url)


@dataclass(frozen=True, config=CONFIG)
class OutputConfig(Section):
    """``output:`` — ``mode`` (MANUAL_CONTROL or RC_CHANNELS_OVERRIDE messages) and
    ``max_thrust_fraction``, a scale in (0, 1] on the axis commands."""

    mode: Literal["manual_control", "rc_override"] = "manual_control"
    max_thrust_fraction: Annotated[float, STRICT, Field(gt=0, le=1), expect("a number in (0, 1]")] = 1.0


@dataclass(frozen=True, config=CONFIG)
class LoopConfig(Section):
    """``loop:`` — ``rate_hz``, the control rate, Hz, in (0, 100] (the paper ran at 10 Hz)."""

    rate_hz: Annotated[Positive, remember("rate_hz"), CHECK_DEFAULT] = 10.0

    @field_validator("rate_hz")
    @classmethod
    def _carried(cls, value: float) -> float:
        if value > MAX_LOOP_RATE_HZ:
            fail(f"expected a number in (0, {MAX_LOOP_RATE_HZ:g}], got {show(value)}: the link cannot carry more "
                 f"than {MAX_LOOP_RATE_HZ:g} Hz of commands")
        return value

    @property
    def period_s(self) -> float:
        """Nominal loop period, s."""
        return 1.0 / self.rate_hz


@dataclass(frozen=True, config=CONFIG)
class MissionConfig(Section):
    """``mission:`` — ``duration_s`` of the controlled run (s, > 0), ``arm`` before and
    ``disarm_at_end``, and the MAVLink message giving depth (``scaled_pressure2`` = the Bar30)."""

    duration_s: Annotated[Positive, remember("duration_s"), CHECK_DEFAULT] = 60.0
    arm: Flag = True
    disarm_at_end: Flag = True
    depth_source: DepthSource = "scaled_pressure2"


@dataclass(frozen=True, config=CONFIG)
class PIDGains(Section):
    """``controller.pid:`` — eq. 33, tau = -kp e - ki ∫e dt - kd e_dot; per-axis gains >= 0:
    N/m, N/(m s), N s/m on x, y, z and N·m/rad, N·m/(rad s), N·m s/rad on the angles."""

    kp: Gain
    ki: Gain
    kd: Gain

    @model_validator(mode="after")
    def _some_demand(self, info: ValidationInfo) -> Self:
        for a in ctx(info).get("axes", ()):
            i = AXES.index(a)
            if self.kp[i] == self.ki[i] == self.kd[i] == 0:
                fail(f"kp, ki and kd are all 0 on controlled axis {a}: it would get no demand")
        return self


@dataclass(frozen=True, config=CONFIG)
class SMCGains(Section):
    """``controller.smc:`` — eq. 35-37, shared by the asymptotic SMC and SMC-FT: ``alpha``
    (eq. 22, 1/s; asmc only), ``kappa`` (eq. 23, 1/s), ``ki`` (eq. 25, units of S per s),
    ``kd`` (eq. 26, N s/m or N·m s/rad), ``switching`` sign (the paper) or sat with a
    ``boundary`` width phi in units of S (kept but unused with sign)."""

    ki: Gain
    kd: Annotated[Vec6, per_axis(False, why="; K_d = 0 gives no output"), AXIS_YAML]
    alpha: DrivenGain | None = None
    kappa: Annotated[Vec6, per_axis(True, fill=5.0), AXIS_YAML] = (5.0,) * 6
    switching: Literal["sign", "sat"] = "sign"
    boundary: Annotated[Vec6, per_axis(True, fill=1.0), AXIS_YAML] | None = None

    @model_validator(mode="after")
    def _required(self, info: ValidationInfo) -> Self:
        if self.alpha is None and ctx(info).get("type") == "asmc":
            fail("required when controller.type is asmc (the constant alpha, eq. 36)", "alpha")
        if self.boundary is None and self.switching == "sat" and yaml_mode(info):
            fail("required when controller.smc.switching is sat", "boundary")
        return self


_ALPHA_C = Default(z=10.0, roll=10.0, yaw=5.0)


@dataclass(frozen=True, config=CONFIG)
class TBGConfig(Section):
    """``controller.tbg:`` — the time-base generator gain alpha(t), eq. 27-29 (NOTES 1):
    ``alpha0`` > 0 (1 + eps, 0 < eps << 1), ``delta`` in (0, 1) (the paper: 0.001), and
    ``alpha_c``, the constant alpha after t_b, 1/s (the paper: 10 depth, 5 heading)."""

    yaml_defaults: ClassVar[dict[str, Default]] = {"alpha_c": _ALPHA_C}
    alpha0: Annotated[float, STRICT, Field(gt=0, allow_inf_nan=False),
                      expect("a positive number (the paper uses 1 + eps, 0 < eps << 1, e.g. 1.005)")] = 1.005
    delta: Annotated[float, STRICT, Field(gt=0, lt=1), expect("a number in (0, 1)")] = 0.001
    alpha_c: Annotated[Vec6, per_axis(False, needs=lambda c: c.get("type") == "smcft"), AXIS_YAML] = vec(_ALPHA_C)


_TAU_LIMIT = Default(z=80.0, roll=10.0, yaw=10.0)


def _axes(value: Any, info: ValidationInfo) -> tuple[str, ...]:
    if not isinstance(value, (list, tuple)):
        fail(f"expected a list of axis names ({', '.join(AXES)}), got {show(value)}")
    if not value:
        fail("expected at least one axis")
    for i, name in enumerate(value):
        pick(name, AXES, i)
        if name in value[:i]:
            fail(f"axis {name} is listed twice", i)
        if name == "pitch":
            fail("pitch cannot be controlled: the vectored BlueROV2 frame has no pitch authority (ArduSub's pitch "
                 "factors are all 0)", i)
    axes = tuple(a for a in AXES if a in value)
    ctx(info)["axes"] = axes  # for the per-axis checks that follow
    return axes


@dataclass(frozen=True, kw_only=True, config=CONFIG)
class ControllerConfig(Section):
    """``controller:`` — the law (pid, asmc, smcft), the DOF it drives (``axes``; the others
    get zero demand), ``t_b_s`` (SMC-FT convergence time t_b, s after the start; smcft only,
    >= two loop periods, <= mission.duration_s), ``tau_limit`` (per-axis clamp on tau, N or
    N·m, may be inf) and the gains of the law."""

    yaml_defaults: ClassVar[dict[str, Default]] = {"tau_limit": _TAU_LIMIT}
    type: Annotated[ControllerType, remember("type"), CHECK_DEFAULT]
    # first, and checked when defaulted too: the per-axis checks below read it
    axes: Annotated[tuple[str, ...], BeforeValidator(_axes), CHECK_DEFAULT] = ("z", "roll", "yaw")
    t_b_s: Positive | None = None
    tau_limit: Annotated[Vec6, per_axis(True, fill=math.inf, allow_inf=True), AXIS_YAML] = vec(_TAU_LIMIT, math.inf)
    pid: PIDGains | None = None
    smc: SMCGains | None = None
    tbg: TBGConfig = TBGConfig()

    @model_validator(mode="after")
    def _consistent(self, info: ValidationInfo) -> Self:
        c = ctx(info)
        if self.type == "smcft":
            if self.t_b_s is None:
                fail("required when controller.type is smcft (the convergence time t_b, s)", "t_b_s")
            if self.t_b_s > c.get("duration_s", math.inf):
                fail(f"{fmt(self.t_b_s)} s is longer than mission.duration_s ({fmt(c['duration_s'])} s)", "t_b_s")
            if "rate_hz" in c and self.t_b_s < 2.0 / c["rate_hz"]:
                fail(f"{fmt(self.t_b_s)} s is shorter than two loop periods at loop.rate_hz = {fmt(c['rate_hz'])} "
                     "(the time-base generator would not be sampled)", "t_b_s")
        elif self.t_b_s is not None:
            fail(f"only used by controller.type smcft, not {self.type} (remove it or set it to null)", "t_b_s")
        if self.pid is None and self.type == "pid":
            fail("required when controller.type is pid (kp, ki, kd)", "pid")
        if self.smc is None and self.type != "pid":
            fail(f"required when controller.type is {self.type} (kappa, ki, kd, ...)", "smc")
        return self

    @property
    def active(self) -> tuple[bool, ...]:
        """Per-DOF mask (DOF order): True where the controller drives the axis."""
        return tuple(a in self.axes for a in AXES)

    @property
    def axis_indices(self) -> tuple[int, ...]:
        """DOF indices (0..5) of :attr:`axes`."""
        return tuple(AXES.index(a) for a in self.axes)


_LIPSCHITZ = Default(z=1.0, roll=5.0, yaw=5.0)


@dataclass(frozen=True, config=CONFIG)
class DifferentiatorConfig(Section):
    """``differentiator:`` — how e_dot is estimated: ``levant`` (eq. 38) with ``lambda1`` > 0,
    ``lambda2`` > 1 (1.5 and 1.1 for L = 1, NOTES 9) scaled by L**0.5 and L, ``lipschitz`` L
    per axis (bound on |f''|, m/s^2 or rad/s^2); or ``euler`` (backward difference) with a
    first-order low-pass ``lowpass_tau_s`` (s). ``init``: first_sample or zero (the paper)."""

    yaml_defaults: ClassVar[dict[str, Default]] = {"lipschitz": _LIPSCHITZ}
    type: Annotated[Literal["levant", "euler"], remember("dtype"), CHECK_DEFAULT] = "levant"
    lambda1: Positive = 1.5
    lambda2: Annotated[float, STRICT, Field(gt=1, allow_inf_nan=False),
                       expect("a number > 1 (j1 must outrun a signal whose derivative is L-Lipschitz)")] = 1.1
    lipschitz: Annotated[Vec6, per_axis(True, fill=1.0, needs=lambda c: c.get("dtype") == "levant"), AXIS_YAML] = \
        vec(_LIPSCHITZ, 1.0)
    init: Literal["first_sample", "zero"] = "first_sample"
    lowpass_tau_s: NonNeg = 0.0

    @model_validator(mode="after")
    def _euler_only(self) -> Self:
        if self.lowpass_tau_s > 0 and self.type != "euler":
            fail(f"only used by differentiator.type euler, not {self.type} (set it to 0)", "lowpass_tau_s")
        return self


@dataclass(frozen=True, config=CONFIG)
class SafetyConfig(Section):
    """``safety:`` — when to stop (s, > 0): vehicle heartbeat silence, depth / attitude age,
    ``depth_frozen_s`` of identical depth readings (a stuck sensor; .inf = off), one-way link
    latency ``max_latency_s`` (half the TIMESYNC round trip); and the depth envelope, m
    (positive down), min < max, that depth references must stay inside."""

    heartbeat_timeout_s: Positive = 2.0
    depth_stale_s: Positive = 0.5
    attitude_stale_s: Positive = 0.5
    depth_frozen_s: PositiveInf = 3.0
    max_latency_s: PositiveInf = 0.15
    min_depth_m: Real = -0.2
    max_depth_m: Real = 10.0

    @model_validator(mode="after")
    def _ordered(self, info: ValidationInfo) -> Self:
        if self.min_depth_m >= self.max_depth_m:
            given = not yaml_mode(info) or "min_depth_m" in ctx(info)["keys"]
            fail(f"min_depth_m ({fmt(self.min_depth_m)} m) must be less than max_depth_m ({fmt(self.max_depth_m)} m)",
                 "min_depth_m" if given else "max_depth_m")
        return self


@dataclass(frozen=True, config=CONFIG)
class LoggingConfig(Section):
    """``logging:`` — ``dir`` the run directories go under (relative to the working
    directory of the run) and ``tlog``: also record a MAVLink telemetry log."""

    dir: NonEmpty = "runs"
    tlog: Flag = True


@dataclass(frozen=True, config=CONFIG)
class SimConfig(Section):
    """``sim:`` — the simulated world of dry runs (``connection.url: sitl``): ``seed`` of every
    random stream, start depth (m) and heading (rad, written ``initial_yaw_deg``), battery (V),
    floor depth (m, or None: open water), constant current (m/s, NED) and its Gauss-Markov
    sigma (m/s), depth noise sigma (m), ``vehicle`` (the simulator's own
    :class:`sitl.params.VehicleParams`, validated by it), and ``positioning`` (a DVL:
    LOCAL_POSITION_NED is sent only then)."""

    yaml_hints: ClassVar[dict[str, str]] = {"initial_yaw_rad": "write initial_yaw_deg (degrees)"}
    seed: Annotated[int, STRICT, Field(ge=0), expect("an integer >= 0")] = 0
    initial_depth_m: Real = 0.2
    initial_yaw_rad: Real = math.radians(240.0)
    battery_v: BatteryVoltage = 14.8
    floor_depth_m: PositiveOrNone = None
    current_ned_mps: Vec3 = (0.0, 0.0, 0.0)
    current_sigma_mps: NonNegative = 0.0
    depth_noise_m: NonNegative = 0.001
    vehicle: VehicleParams = VehicleParams()
    positioning: Flag = True

    @field_validator("vehicle", mode="before")
    @classmethod
    def _vehicle(cls, value: Any) -> Any:
        if value is None:
            return {}
        if not isinstance(value, (dict, VehicleParams)):
            fail(f"expected a mapping of simulator vehicle parameters, got {show(value)}")
        return value

    @model_validator(mode="after")
    def _above_floor(self) -> Self:
        if self.floor_depth_m is not None and self.initial_depth_m > self.floor_depth_m:
            fail(f"{fmt(self.initial_depth_m)} m is below sim.floor_depth_m ({fmt(self.floor_depth_m)} m)",
                 "initial_depth_m")
        return self


# --- trajectory: one reference per driven axis, a discriminated union on ``type`` ---------

#: per type, the keys in the axis's unit (written ``_deg`` on angle axes)
UNIT_KEYS = {"constant": ("value",), "sinusoid": ("offset", "amplitude"), "move": ("target",),
             "waypoints": ("points",), "along_path": ()}


class _Tagged(Section):
    type: str

    @property
    def kind(self) -> str:
        """The ``type`` tag (``"constant"``, ...), the name the control code uses."""
        return self.type


@dataclass(frozen=True, config=CONFIG)
class ConstantRef(_Tagged):
    """``{type: constant, value | value_deg}``."""

    value: Real
    type: Literal["constant"] = "constant"

@dataclass(frozen=True, config=CONFIG)
class SinusoidRef(_Tagged):
    """``{type: sinusoid, ...}`` — eq. 31: offset + amplitude sin(2 pi t / period_s + phase_rad);
    amplitude >= 0, period T > 0 s (NOTES 4: omega = 2 pi / T), phase written ``phase_deg``."""

    offset: Real
    amplitude: NonNeg
    period_s: Positive
    phase_rad: Real = 0.0
    type: Literal["sinusoid"] = "sinusoid"

@dataclass(frozen=True, config=CONFIG)
class MoveRef(_Tagged):
    """``{type: move, target | target_deg, duration_s}`` — a smooth move from the pose measured
    when the controller starts to ``target``, over ``duration_s`` (<= mission.duration_s)."""

    target: Real
    duration_s: Positive
    type: Literal["move"] = "move"

    @field_validator("duration_s")
    @classmethod
    def _fits(cls, value: float, info: ValidationInfo) -> float:
        total = ctx(info).get("duration_s", math.inf)
        if value > total:
            fail(f"{fmt(value)} s is longer than mission.duration_s ({fmt(total)} s)")
        return value

def _two(value: Any) -> Any:
    if isinstance(value, (list, tuple)) and len(value) < 2:
        fail("expected at least two [t_s, value] points (use type: constant for one value)")
    return value


def _increasing(points: tuple[tuple[float, float], ...]) -> tuple[tuple[float, float], ...]:
    for i in range(1, len(points)):
        if points[i][0] <= points[i - 1][0]:
            fail(f"times must be strictly increasing, got {fmt(points[i][0])} after {fmt(points[i - 1][0])}", i, 0)
    return points


Points = Annotated[tuple[Annotated[tuple[NonNeg, Real], expect("a [t_s, value] pair")], ...],
                   expect("a list of [t_s, value] pairs"), AfterValidator(_increasing), BeforeValidator(_two)]


@dataclass(frozen=True, config=CONFIG)
class WaypointsRef(_Tagged):
    """``{type: waypoints, points | points_deg: [[t_s, value], ...]}`` — at least two points,
    times >= 0 s after the controller starts, strictly increasing."""

    points: Points
    type: Literal["waypoints"] = "waypoints"

@dataclass(frozen=True, config=CONFIG)
class AlongPathRef(_Tagged):
    """``yaw: {type: along_path, offset_deg}`` — heading along the ``plane`` path's tangent
    plus ``offset_rad`` (pi flies it backwards); yaw only, with a plane."""

    offset_rad: Real = 0.0
    type: Literal["along_path"] = "along_path"

@dataclass(frozen=True, config=CONFIG)
class CircleRef(_Tagged):
    """``plane: {type: circle, center: [x, y], radius, period_s, clockwise, start_deg}``: NED
    centre (m), radius (m) and one lap (s) > 0, clockwise seen from above, start bearing from
    the centre (0 = north)."""

    radius: Positive
    period_s: Positive
    center: XY = (0.0, 0.0)
    clockwise: Flag = True
    start_rad: Real = 0.0
    type: Literal["circle"] = "circle"

@dataclass(frozen=True, config=CONFIG)
class LawnmowerRef(_Tagged):
    """``plane: {type: lawnmower, origin, length, spacing, legs, speed_mps, turn_s}`` — legs
    along x of ``length`` m, alternately +x and -x, ``spacing`` m apart in +y, at ``speed_mps``;
    the vehicle stops and turns at each corner for ``turn_s`` s."""

    length: Positive
    spacing: Positive
    legs: Annotated[int, STRICT, Field(ge=1, le=1000), expect("an integer in 1..1000")]
    speed_mps: Positive
    origin: XY = (0.0, 0.0)
    turn_s: Positive = 5.0
    type: Literal["lawnmower"] = "lawnmower"


Reference = ConstantRef | SinusoidRef | MoveRef | WaypointsRef | AlongPathRef
TrajectoryRef = Annotated[Reference, Field(discriminator="type")]
PlaneRef = Annotated[CircleRef | LawnmowerRef, Field(discriminator="type")]
REFERENCES: dict[str, type[Section]] = {c.type: c for c in get_args(Reference)}
TRAJECTORY_TYPES, PLANE_TYPES = tuple(REFERENCES), (CircleRef.type, LawnmowerRef.type)


def _yaml_ref(raw: Any, axis: str) -> dict[str, Any]:
    """Check a reference's keys as written for ``axis``; angle-unit keys lose ``_deg``."""
    if not isinstance(raw, dict):
        fail(f"expected a mapping with a type ({', '.join(TRAJECTORY_TYPES)}), got {show(raw)}", axis)
    if "type" not in raw:
        fail(f"required key is missing (one of {', '.join(TRAJECTORY_TYPES)})", axis, "type")
    kind = pick(raw["type"], TRAJECTORY_TYPES, axis, "type")
    angle = axis in ANGLE_AXES
    unit = [k + "_deg" if angle else k for k in UNIT_KEYS[kind]]
    allowed = ["type", *unit, *(k for k in REFERENCES[kind].yaml_keys() if k not in (*UNIT_KEYS[kind], "type"))]
    out: dict[str, Any] = {}
    for key, value in raw.items():
        if key not in allowed:
            base = key[:-4] if key.endswith("_deg") else key
            if base in UNIT_KEYS[kind]:
                hint = (f"; {axis} is an angle axis: write {base}_deg (degrees)" if angle
                        else f"; {axis} is a length axis: write {base} (metres)")
            else:
                hint = ""
            fail(f"unknown key (expected one of: {', '.join(allowed)}){hint}", axis, str(key))
        out[key[:-4] if key in unit and angle else key] = value
    if kind == "along_path" and axis != "yaw":
        fail("along_path is a heading: only trajectory.yaw can use it", axis, "type")
    return out


@dataclass(frozen=True, config=CONFIG)
class TrajectoryConfig(Section):
    """``trajectory:`` — a reference for every axis in ``controller.axes`` (None elsewhere);
    with ``plane`` (circle, lawnmower) the path gives x and y together."""

    x: TrajectoryRef | None = None
    y: TrajectoryRef | None = None
    z: TrajectoryRef | None = None
    roll: TrajectoryRef | None = None
    pitch: TrajectoryRef | None = None
    yaw: TrajectoryRef | None = None
    plane: PlaneRef | None = None

    @model_validator(mode="before")
    @classmethod
    def _refs(cls, data: Any, info: ValidationInfo) -> Any:
        if not yaml_mode(info) or not isinstance(data, dict):
            return data
        axes: tuple[str, ...] = ctx(info).get("axes", AXES)
        out = dict(data)
        if "plane" in data:
            if "x" not in axes or "y" not in axes:
                fail(f"a plane path drives x and y: put both in controller.axes ({', '.join(axes)})", "plane")
            for a in ("x", "y"):
                if a in data:
                    fail("give either trajectory.plane or trajectory.x / trajectory.y, not both", a)
            plane = data["plane"]
            if not isinstance(plane, dict) or "type" not in plane:
                fail(f"expected a mapping with a type ({', '.join(PLANE_TYPES)}), got {show(plane)}",
                     *(("plane", "type") if isinstance(plane, dict) else ("plane",)))
            pick(plane["type"], PLANE_TYPES, "plane", "type")
        for a in AXES:
            if a in data:
                if a not in axes:
                    fail(f"axis {a} is not in controller.axes ({', '.join(axes)}): nothing would follow it", a)
                out[a] = _yaml_ref(data[a], a)
        return out

    @model_validator(mode="after")
    def _complete(self, info: ValidationInfo) -> Self:
        if isinstance(self.yaw, AlongPathRef) and self.plane is None:
            fail("yaw along_path needs a trajectory.plane path to follow", "yaw")
        for a in ctx(info).get("axes", ()):
            if getattr(self, a) is None and not (self.plane is not None and a in ("x", "y")):
                fail(f"missing: {a} is in controller.axes, so it needs a trajectory", a)
        if yaml_mode(info):  # the angle axes were checked in degrees: store radians
            for a in ANGLE_AXES:
                ref = getattr(self, a)
                if ref is not None:
                    object.__setattr__(self, a, _to_radians(ref))
        return self

    def items(self) -> list[tuple[str, Reference]]:
        """(axis name, reference) for the axes that have one, in DOF order."""
        return [(a, getattr(self, a)) for a in AXES if getattr(self, a) is not None]

    def by_index(self) -> dict[int, Reference]:
        """{DOF index 0..5: reference} for the axes that have one."""
        return {AXES.index(a): ref for a, ref in self.items()}


def _to_radians(ref: Any) -> Any:
    """A reference checked in degrees, its values (``UNIT_KEYS``) converted to radians."""
    r = math.radians
    values = {k: tuple((t, r(v)) for t, v in ref.points) if k == "points" else r(getattr(ref, k))
              for k in UNIT_KEYS[ref.type]}
    return dataclasses.replace(ref, **values) if values else ref



# --- the whole profile -------------------------------------------------------------------

#: At most this many vehicles in one fleet section.
MAX_FLEET = 32


def _name(name: str) -> str:
    if any(c in name for c in "/\\") or any(ord(c) < 32 for c in name):
        fail(f"expected a name without slashes or control characters, got {show(name)}")
    return name


def _fleet(value: Any) -> tuple[FrozenDict, ...] | None:
    """The members' overrides, shape only (each member is validated as a whole profile by
    :func:`gcs.profile.yaml_io.parse_profile`)."""
    if value is None or (isinstance(value, tuple) and all(isinstance(m, FrozenDict) for m in value)):
        return value
    if not isinstance(value, list) or not value:
        fail(f"expected a non-empty list of per-vehicle overrides, got {show(value)}")
    if len(value) > MAX_FLEET:
        fail(f"at most {MAX_FLEET} vehicles, got {len(value)}")
    for i, member in enumerate(value):
        if not isinstance(member, dict):
            fail(f"expected a mapping of profile keys to override, got {show(member)}", i)
        if "fleet" in member:
            fail("a fleet member cannot have a fleet of its own", i, "fleet")
    return tuple(freeze(m) for m in value)


@dataclass(frozen=True, kw_only=True, config=CONFIG)
class Profile(Section):
    """A whole validated mission profile.

    ``name`` defaults to the file's stem; ``fleet`` holds per-vehicle override mappings (see
    :func:`gcs.profile.fleet_members`); ``source`` is where it was read from (not part of
    equality, not written out).
    """

    # Field order is validation order: loop and mission before the controller (t_b_s needs
    # them), the controller before the sections that depend on its axes.
    name: Annotated[NonEmpty, AfterValidator(_name)]
    description: Text = ""
    connection: ConnectionConfig = ConnectionConfig()
    output: OutputConfig = OutputConfig()
    loop: LoopConfig = LoopConfig()
    mission: MissionConfig = MissionConfig()
    controller: ControllerConfig
    differentiator: DifferentiatorConfig = DifferentiatorConfig()
    trajectory: TrajectoryConfig
    safety: SafetyConfig = SafetyConfig()
    logging: LoggingConfig = LoggingConfig()
    sim: SimConfig = SimConfig()
    fleet: Annotated[tuple[FrozenDict, ...] | None, BeforeValidator(_fleet)] = None
    source: str = dataclasses.field(default="<profile>", compare=False)

    @model_validator(mode="before")
    @classmethod
    def _implicit(cls, data: Any, info: ValidationInfo) -> Any:
        """YAML mode: the name defaults to the file's stem; the sections whose values other
        checks use are validated from {} when absent (an absent trajectory then reports every
        driven axis as lacking its reference)."""
        if not yaml_mode(info) or not isinstance(data, dict):
            return data
        stem = Path(ctx(info).get("source", "")).stem.strip("<>")
        absent = dict.fromkeys(("loop", "mission", "differentiator", "trajectory"))  # validated from {}
        return {"name": stem or "profile", **absent, **data}

    @model_validator(mode="after")
    def _envelope(self) -> Self:
        """Depth references inside [min_depth_m, max_depth_m]; for a dry run, the start too."""
        lo, hi = self.safety.min_depth_m, self.safety.max_depth_m
        env = f"outside the safety envelope [{fmt(lo)}, {fmt(hi)}] m (safety.min_depth_m, safety.max_depth_m)"
        z = self.trajectory.z
        if isinstance(z, ConstantRef) and not lo <= z.value <= hi:
            fail(f"depth {fmt(z.value)} m is {env}", "trajectory", "z", "value")
        if isinstance(z, SinusoidRef):
            for extreme in (z.offset - z.amplitude, z.offset + z.amplitude):
                if not lo <= extreme <= hi:
                    fail(f"the sinusoid (offset {fmt(z.offset)} m ± amplitude {fmt(z.amplitude)} m) reaches "
                         f"{fmt(extreme)} m, {env}", "trajectory", "z")
        if isinstance(z, MoveRef) and not lo <= z.target <= hi:
            fail(f"depth {fmt(z.target)} m is {env}", "trajectory", "z", "target")
        if isinstance(z, WaypointsRef):
            for i, (_, v) in enumerate(z.points):
                if not lo <= v <= hi:
                    fail(f"depth {fmt(v)} m is {env}", "trajectory", "z", "points", i, 1)
        # The sim section only matters for dry runs; there, starting outside the envelope
        # would stop the run at once.
        if self.connection.url == "sitl" and not lo <= self.sim.initial_depth_m <= hi:
            fail(f"{fmt(self.sim.initial_depth_m)} m is {env} (dry run)", "sim", "initial_depth_m")
        return self
