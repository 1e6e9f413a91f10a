"""The profile's value types, the :class:`Section` base, and the trajectory section with its references.

A failed check raises a :class:`PydanticCustomError` of type ``"profile"`` (:func:`fail`), the key path below the
checked value in ``ctx["at"]``. Only YAML input (context ``{"yaml": True}``) reads ``_deg`` keys, refuses unknown
keys and checks per-axis values against ``controller.axes``, a fact its field puts in the context (field order).
"""

from __future__ import annotations

import dataclasses
import difflib
import functools
import math
from collections.abc import Callable, Iterable, Mapping
from typing import Annotated, Any, Literal, NoReturn, Self, get_args

from pydantic import (
    AfterValidator,
    BeforeValidator,
    ConfigDict,
    Field,
    GetCoreSchemaHandler,
    TypeAdapter,
    ValidationError,
    ValidationInfo,
    WrapValidator,
    field_validator,
    model_validator,
)
from pydantic.dataclasses import dataclass
from pydantic_core import ArgsKwargs, CoreSchema, PydanticCustomError, core_schema

from gcs.control import DOF as AXES

ANGLE_AXES = AXES[3:]
Vec6 = tuple[float, float, float, float, float, float]
KeyPath = tuple[str | int, ...]
_TWO = "expected at least two [t_s, value] points (use type: constant for one value)"
CONFIG = ConfigDict(extra="forbid")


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


def fail(problem: str, *at: str | int) -> NoReturn:
    """Raise the profile's one error: ``problem`` at ``at`` below the value being checked."""
    raise PydanticCustomError("profile", "{problem}", {"problem": problem, "at": at})


def did_you_mean(word: object, choices: Iterable[str]) -> str:
    close = difflib.get_close_matches(str(word), list(choices), n=1, cutoff=0.6)
    return f"; did you mean {close[0]!r}?" if close else ""


def not_one_of(value: Any, options: Iterable[str]) -> str:
    """The problem of a ``value`` that is not one of ``options`` (with a did-you-mean)."""
    hint = did_you_mean(value, options) if isinstance(value, str) else ""
    return f"expected one of {', '.join(options)}, got {show(value)}{hint}"


def pick(value: Any, options: tuple[str, ...], *at: str | int) -> str:
    """``value`` if it is one of ``options``, else the error."""
    if not isinstance(value, str) or value not in options:
        fail(not_one_of(value, options), *at)
    return value


def ctx(info: ValidationInfo) -> dict[str, Any]:
    """The validation context: ``yaml`` (YAML input) and the cross-field facts."""
    return info.context if isinstance(info.context, dict) else {}


def expect(what: str) -> WrapValidator:
    """pydantic's (strict) check of the type under it, worded "expected <what>, got <value>" unless worded already."""

    def wrap(value: Any, handler: Callable[[Any], Any]) -> Any:
        try:
            return handler(value)
        except ValidationError as err:
            if all(e["type"] == "profile" for e in err.errors()):
                raise
            fail(f"expected {what}, got {show(value)}")
    return WrapValidator(wrap)


def remember(key: str) -> AfterValidator:
    """Put the value in the context under ``key`` for later checks (with :data:`CHECK_DEFAULT`: absent keys too)."""

    def keep(value: Any, info: ValidationInfo) -> Any:
        ctx(info)[key] = value
        return value
    return AfterValidator(keep)


STRICT = Field(strict=True)
CHECK_DEFAULT = Field(validate_default=True)
Real = Annotated[float, STRICT, Field(allow_inf_nan=False), expect("a number")]
Positive = Annotated[float, STRICT, Field(gt=0, allow_inf_nan=False), expect("a positive number")]
PositiveInf = Annotated[float, STRICT, Field(gt=0), expect("a positive number")]
NonNeg = Annotated[float, STRICT, Field(ge=0, allow_inf_nan=False), expect("a number >= 0")]
SysId = Annotated[int, STRICT, Field(ge=1, le=255), expect("an integer in 1..255")]
Flag = Annotated[bool, STRICT, expect("true or false")]
Text = Annotated[str, STRICT, expect("a string")]
NonEmpty = Annotated[Text, AfterValidator(lambda v: v if v.strip() else fail("expected a non-empty string"))]
XY = Annotated[tuple[Real, Real], expect("[x_m, y_m]")]


class Default(dict[str, float]):
    """A per-axis default as written (``{z: 80, roll: 10, yaw: 10}``), validated against ``controller.axes``."""


def default(**axes: float) -> Any:
    """A per-axis field's default, stated once."""
    return Field(default_factory=lambda: Default(axes), validate_default=True)


def vec(values: Mapping[str, float], fill: float = 0.0) -> Vec6:
    """Per-axis tuple from {axis: value}, the others ``fill`` (DOF order)."""
    a = [float(values.get(name, fill)) for name in AXES]
    return (a[0], a[1], a[2], a[3], a[4], a[5])


@dataclasses.dataclass(frozen=True)
class PerAxis:
    """The per-axis type, ``Annotated[Vec6, PerAxis(...)]``: a number or {axis: number} (a 6-sequence from Python),
    stored in DOF order, written as one number when all six are equal, else the non-zero axes. ``positive=False``
    (gains): >= 0, missing and undriven axes 0, > 0 on the driven axes if ``needs(context)``. ``positive=True``
    (limits, rates, widths): > 0, every driven axis given if ``needs(context)``, the others ``fill``."""
    positive: bool
    fill: float = 0.0
    allow_inf: bool = False
    why: str = ""
    needs: Callable[[dict[str, Any]], bool] = lambda c: True

    def __get_pydantic_core_schema__(self, source: Any, handler: GetCoreSchemaHandler) -> CoreSchema:
        dump = core_schema.plain_serializer_function_ser_schema(
            lambda v: v[0] if all(x == v[0] for x in v) else {a: x for a, x in zip(AXES, v, strict=True) if x})
        return core_schema.with_info_before_validator_function(self.check, handler(source), serialization=dump)

    @functools.cached_property
    def scalar(self) -> TypeAdapter[float]:
        return TypeAdapter(PositiveInf if self.allow_inf else Positive if self.positive else NonNeg)

    def one(self, value: Any, at: KeyPath) -> float:
        try:
            return float(self.scalar.validate_python(value))
        except ValidationError as err:
            fail(err.errors()[0]["msg"], *at)

    def check(self, value: Any, info: ValidationInfo) -> Vec6:
        if isinstance(value, (list, tuple)) and len(value) == 6 and not ctx(info).get("yaml"):
            return vec({a: self.one(v, (i,)) for i, (a, v) in enumerate(zip(AXES, value, strict=True))})
        if isinstance(value, Mapping):
            for key in value:
                if key not in AXES:
                    fail(f"unknown axis {show(key)} (expected one of: {', '.join(AXES)}){did_you_mean(key, AXES)}",
                         *((key,) if isinstance(key, str) else ()))
            given = {a: self.one(value[a], (a,)) for a in value}
        elif isinstance(value, bool) or not isinstance(value, (int, float)):
            fail(f"expected {'a positive number' if self.positive else 'a number >= 0'} or a mapping of axis name "
                 f"to number ({', '.join(AXES)}), got {show(value)}")
        else:
            given = dict.fromkeys(AXES, self.one(value, ()))
        axes: tuple[str, ...] | None = ctx(info).get("axes")
        if axes is None:
            return vec(given, self.fill)
        for a in axes if self.needs(ctx(info)) else ():
            if a not in given:
                extra = "" if self.positive else " (missing axes are 0)"
                note = " (the default covers z, roll and yaw only)" if isinstance(value, Default) else ""
                fail(f"missing: {a} is in controller.axes, so it needs a positive value{extra}{self.why}{note}", a)
            if not given[a] > 0:
                at = (a,) if isinstance(value, Mapping) else ()
                shown = value[a] if isinstance(value, Mapping) else value
                fail(f"expected a positive number on controlled axis {a}, got {show(shown)}{self.why}", *at)
        return vec(given, self.fill) if self.positive else vec({a: v for a, v in given.items() if a in axes})


Gain = Annotated[Vec6, PerAxis(False, needs=lambda c: False)]


def radians(key: str, value: Any) -> tuple[str, Any]:
    """``(x_deg, degrees)`` as ``(x_rad, radians)`` (a wrong value unchanged, for its error)."""
    ok = isinstance(value, (int, float)) and not isinstance(value, bool)
    return key[:-4] + "_rad", math.radians(value) if ok else value


def yaml_key(key: str, kind: str | None = None, angle: bool = False) -> str:
    """A stored key as YAML writes it: ``*_rad`` as ``*_deg``, on an angle axis the :data:`UNIT_KEYS` too."""
    if key.endswith("_rad"):
        return key[:-4] + "_deg"
    return key + "_deg" if angle and key in UNIT_KEYS.get(str(kind), ()) else key


class Section:
    """Base of every section: in YAML mode null is empty, a non-mapping or an unknown key refused (with the known
    ones), ``*_deg`` keys become ``*_rad`` fields in radians (a reference's :data:`UNIT_KEYS` on an angle axis, the
    context's ``axis``: the plain name, in degrees until :class:`TrajectoryConfig` converts them)."""

    @model_validator(mode="before")
    @classmethod
    def _from_yaml(cls, data: Any, info: ValidationInfo) -> Any:
        if not ctx(info).get("yaml") or isinstance(data, (cls, ArgsKwargs)):
            return data
        if data is None:
            data = {}
        if not isinstance(data, Mapping):
            fail(f"expected a mapping, got {show(data)}")
        kind, axis = getattr(cls, "type", None), ctx(info).get("axis", "")
        names = sorted((n for n in getattr(cls, "__dataclass_fields__", {}) if n != "source"), key="type".__ne__)
        keys = {yaml_key(n, kind, axis in ANGLE_AXES): n for n in names}  # {as written: field}, the tag first
        ctx(info)["keys"] = tuple(data)  # as written, for the section's own after-checks
        for key in data:
            if not isinstance(key, str):
                fail(f"keys must be strings, got {show(key)}", str(key))
            if key not in keys:
                deg, base = key[:-4] + "_deg", key.removesuffix("_deg")
                hint = f"; write {deg} (degrees)" if key.endswith("_rad") and deg in keys else did_you_mean(key, keys)
                if base in UNIT_KEYS.get(str(kind), ()):
                    hint = (f"; {axis} is an angle axis: write {base}_deg (degrees)" if axis in ANGLE_AXES
                            else f"; {axis} is a length axis: write {base} (metres)")
                fail(f"unknown key (expected one of: {', '.join(keys)}){hint}", key)
        return dict(radians(k, v) if keys[k].endswith("_rad") else (keys[k], v) for k, v in data.items())


def thaw(value: Any) -> Any:
    """Plain data: mappings to dicts, tuples to lists (what ``yaml.safe_dump`` writes)."""
    if isinstance(value, Mapping):
        return {k: thaw(v) for k, v in value.items()}
    return [thaw(v) for v in value] if isinstance(value, (list, tuple)) else value


# --- trajectory: one reference per driven axis, a discriminated union on ``type`` ---------

#: per type, the keys in the axis's unit (written ``_deg`` on angle axes)
UNIT_KEYS = {"constant": ("value",), "sinusoid": ("offset", "amplitude"), "move": ("target",),
             "waypoints": ("points",), "along_path": (), "hold": ()}


class _Tagged(Section):
    type: str

    @property
    def kind(self) -> str:
        """The ``type`` tag, the name the control code uses."""
        return self.type


@dataclass(frozen=True, config=CONFIG)
class ConstantRef(_Tagged):
    """``{type: constant, value | value_deg}``."""
    value: Real
    type: Literal["constant"] = "constant"


@dataclass(frozen=True, config=CONFIG)
class HoldRef(_Tagged):
    """``{type: hold}``: the value measured on the axis when the controller starts, held
    (a depth or heading hold: the reference anchors where the vehicle is)."""
    type: Literal["hold"] = "hold"


@dataclass(frozen=True, config=CONFIG)
class SinusoidRef(_Tagged):
    """Eq. 31: offset + amplitude sin(2 pi t / period_s + phase_rad) (NOTES 4: omega = 2 pi / T)."""
    offset: Real
    amplitude: NonNeg
    period_s: Positive
    phase_rad: Real = 0.0
    type: Literal["sinusoid"] = "sinusoid"


def _within_mission(value: float, info: ValidationInfo) -> float:
    if value > (total := ctx(info).get("duration_s", math.inf)):
        fail(f"{value:g} s is longer than mission.duration_s ({total:g} s)")
    return value


@dataclass(frozen=True, config=CONFIG)
class MoveRef(_Tagged):
    """A smooth move from the pose measured when the controller starts to ``target`` over ``duration_s``."""
    target: Real
    duration_s: Annotated[Positive, AfterValidator(_within_mission)]
    type: Literal["move"] = "move"


def _increasing(points: tuple[tuple[float, float], ...]) -> tuple[tuple[float, float], ...]:
    for i in range(1, len(points)):
        if points[i][0] <= points[i - 1][0]:
            fail(f"times must be strictly increasing, got {points[i][0]:g} after {points[i - 1][0]:g}", i, 0)
    return points


@dataclass(frozen=True, config=CONFIG)
class WaypointsRef(_Tagged):
    """``points: [[t_s, value], ...]``, t_s after the controller starts."""
    points: Annotated[tuple[Annotated[tuple[NonNeg, Real], expect("a [t_s, value] pair")], ...],
                      expect("a list of [t_s, value] pairs"), AfterValidator(_increasing),
                      BeforeValidator(lambda v: fail(_TWO) if isinstance(v, (list, tuple)) and len(v) < 2 else v)]
    type: Literal["waypoints"] = "waypoints"


@dataclass(frozen=True, config=CONFIG)
class AlongPathRef(_Tagged):
    """Yaw only: heading along the ``plane`` path's tangent plus ``offset_rad`` (pi flies it backwards)."""
    offset_rad: Real = 0.0
    type: Literal["along_path"] = "along_path"

    @model_validator(mode="after")
    def _heading(self, info: ValidationInfo) -> Self:
        if ctx(info).get("axis", "yaw") != "yaw":
            fail("along_path is a heading: only trajectory.yaw can use it", "type")
        return self


@dataclass(frozen=True, config=CONFIG)
class CircleRef(_Tagged):
    """NED ``center`` (m), ``radius`` (m), one lap ``period_s``, ``clockwise`` seen from above, start bearing from
    the centre (0 = north)."""
    radius: Positive
    period_s: Positive
    center: XY = (0.0, 0.0)
    clockwise: Flag = True
    start_rad: Real = 0.0
    type: Literal["circle"] = "circle"


@dataclass(frozen=True, config=CONFIG)
class LawnmowerRef(_Tagged):
    """Legs along x of ``length`` m, alternately +x and -x, ``spacing`` m apart in +y, at ``speed_mps``; stops and
    turns ``turn_s`` s at each corner."""
    length: Positive
    spacing: Positive
    legs: Annotated[int, STRICT, Field(ge=1, le=1000), expect("an integer in 1..1000")]
    speed_mps: Positive
    origin: XY = (0.0, 0.0)
    turn_s: Positive = 5.0
    type: Literal["lawnmower"] = "lawnmower"


Reference = ConstantRef | HoldRef | SinusoidRef | MoveRef | WaypointsRef | AlongPathRef
TrajectoryRef = Annotated[Reference, Field(discriminator="type")]
PlaneRef = Annotated[CircleRef | LawnmowerRef, Field(discriminator="type")]
TRAJECTORY_TYPES: tuple[str, ...] = tuple(c.type for c in get_args(Reference))
PLANE_TYPES = (CircleRef.type, LawnmowerRef.type)


@dataclass(frozen=True, config=CONFIG)
class TrajectoryConfig(Section):
    """``trajectory:`` — a reference per axis in ``controller.axes`` (None elsewhere); a ``plane`` path gives x, y."""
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
        if not ctx(info).get("yaml") or not isinstance(data, dict):
            return data
        axes: tuple[str, ...] = ctx(info).get("axes", AXES)
        if "plane" in data:
            if "x" not in axes or "y" not in axes:
                fail(f"a plane path drives x and y: put both in controller.axes ({', '.join(axes)})", "plane")
            for a in ("x", "y"):
                if a in data:
                    fail("give either trajectory.plane or trajectory.x / trajectory.y, not both", a)
        for a in AXES:
            if a in data and a not in axes:
                fail(f"axis {a} is not in controller.axes ({', '.join(axes)}): nothing would follow it", a)
        return data

    @field_validator(*AXES, "plane", mode="before")
    @classmethod
    def _axis(cls, value: Any, info: ValidationInfo) -> Any:
        ctx(info)["axis"] = info.field_name  # for the reference's keys (in the axis's unit)
        if ctx(info).get("yaml") and not isinstance(value, dict):  # null too: written, so meant
            types = PLANE_TYPES if info.field_name == "plane" else TRAJECTORY_TYPES
            fail(f"expected a mapping with a type ({', '.join(types)}), got {show(value)}")
        return value

    @model_validator(mode="after")
    def _complete(self, info: ValidationInfo) -> Self:
        if isinstance(self.yaw, AlongPathRef) and self.plane is None:
            fail("yaw along_path needs a trajectory.plane path to follow", "yaw")
        for a in ctx(info).get("axes", ()):
            if getattr(self, a) is None and not (self.plane is not None and a in ("x", "y")):
                fail(f"missing: {a} is in controller.axes, so it needs a trajectory", a)
        for a in ANGLE_AXES if ctx(info).get("yaml") else ():  # checked in degrees as written: store radians
            if (ref := getattr(self, a)) is not None and UNIT_KEYS[ref.type]:
                values = {k: tuple((t, math.radians(v)) for t, v in ref.points) if k == "points" else
                          math.radians(getattr(ref, k)) for k in UNIT_KEYS[ref.type]}
                object.__setattr__(self, a, dataclasses.replace(ref, **values))
        return self

    def items(self) -> list[tuple[str, Reference]]:
        """(axis name, reference) in DOF order, the axes that have one."""
        return [(a, getattr(self, a)) for a in AXES if getattr(self, a) is not None]

    def by_index(self) -> dict[int, Reference]:
        """{DOF index 0..5: reference}."""
        return {AXES.index(a): ref for a, ref in self.items()}
