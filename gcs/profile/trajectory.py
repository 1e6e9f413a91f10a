"""``trajectory:`` — one reference per driven axis (a discriminated union on ``type``), or a ``plane`` path.

On an angle axis (roll, pitch, yaw) a reference's values in the axis' unit (:data:`UNIT_KEYS`) are written
``*_deg``: the axis field's own annotated check (:func:`_written`) reads them, by the field's name, into the plain
field in degrees, and :class:`TrajectoryConfig` stores radians once every reference has passed its checks (so a
bad value is shown as written). Which axes need a reference is ``controller.axes``: the profile checks that.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping
from typing import Annotated, Any, Literal, Self, get_args

from pydantic import AfterValidator, BeforeValidator, Field, ValidationInfo, model_validator
from pydantic.dataclasses import dataclass

from gcs.profile.types import (
    ANGLE_AXES,
    AXES,
    CONFIG,
    STRICT,
    XY,
    Flag,
    NonNeg,
    Positive,
    Real,
    Section,
    as_fields,
    expect,
    fail,
    from_yaml,
    show,
    unknown_key,
    written_keys,
)

_TWO = "expected at least two [t_s, value] points (use type: constant for one value)"


#: per type, the keys in the axis's unit (written ``_deg`` on angle axes)
UNIT_KEYS = {"constant": ("value",), "sinusoid": ("offset", "amplitude"), "move": ("target",),
             "waypoints": ("points",), "along_path": (), "hold": ()}


class _Tagged:
    """A reference: YAML keys are read by the axis field that holds it (:func:`_written`), not by itself."""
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


@dataclass(frozen=True, config=CONFIG)
class MoveRef(_Tagged):
    """A smooth move from the pose measured when the controller starts to ``target`` over ``duration_s``."""
    target: Real
    duration_s: Positive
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


def yaml_key(key: str, kind: str | None = None, angle: bool = False) -> str:
    """A stored key as YAML writes it: ``*_rad`` as ``*_deg``, on an angle axis the :data:`UNIT_KEYS` too."""
    if key.endswith("_rad"):
        return key[:-4] + "_deg"
    return key + "_deg" if angle and key in UNIT_KEYS.get(str(kind), ()) else key


_CLASSES: dict[str, Any] = {c.type: c for c in (*get_args(Reference), CircleRef, LawnmowerRef)}


def _written(value: Any, info: ValidationInfo) -> Any:
    """An axis' reference as YAML writes it, read into its fields: keys in the axis' unit (:data:`UNIT_KEYS`)
    are ``*_deg`` on an angle axis (the field's name says which axis), degrees kept until :class:`TrajectoryConfig`
    stores radians. An unknown ``type`` is left to the union's own error."""
    if not from_yaml(info):
        return value
    axis = info.field_name or ""
    if not isinstance(value, Mapping):  # null too: written, so meant
        fail(f"expected a mapping with a type ({', '.join(PLANE_TYPES if axis == 'plane' else TRAJECTORY_TYPES)}), "
             f"got {show(value)}")
    kind = value.get("type")
    if not isinstance(kind, str) or (cls := _CLASSES.get(kind)) is None:
        return value
    angle, units = axis in ANGLE_AXES, UNIT_KEYS.get(kind, ())
    keys = {yaml_key(n, kind, angle) if n in units else k: n for k, n in written_keys(cls.__dataclass_fields__).items()}
    for key in value:
        base = key.removesuffix("_deg") if isinstance(key, str) else key
        if key not in keys and base in units:
            unknown_key(key, keys, f"; {axis} is an angle axis: write {base}_deg (degrees)" if angle
                        else f"; {axis} is a length axis: write {base} (metres)")
    return as_fields(value, keys)


Axis = Annotated[TrajectoryRef | None, BeforeValidator(_written)]
Plane = Annotated[PlaneRef | None, BeforeValidator(_written)]


@dataclass(frozen=True, config=CONFIG)
class TrajectoryConfig(Section):
    """``trajectory:`` — a reference per axis in ``controller.axes`` (None elsewhere); a ``plane`` path gives x, y
    (:func:`check_axes`: which axes need one)."""
    x: Axis = None
    y: Axis = None
    z: Axis = None
    roll: Axis = None
    pitch: Axis = None
    yaw: Axis = None
    plane: Plane = None

    @model_validator(mode="after")
    def _complete(self, info: ValidationInfo) -> Self:
        for a in AXES:
            if isinstance(getattr(self, a), AlongPathRef) and a != "yaw":
                fail("along_path is a heading: only trajectory.yaw can use it", a, "type")
        if isinstance(self.yaw, AlongPathRef) and self.plane is None:
            fail("yaw along_path needs a trajectory.plane path to follow", "yaw")
        if self.plane is not None and (self.x is not None or self.y is not None):
            fail("give either trajectory.plane or trajectory.x / trajectory.y, not both", "x" if self.x else "y")
        for a in ANGLE_AXES if from_yaml(info) else ():  # checked in degrees as written: store radians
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


def check_axes(trajectory: TrajectoryConfig, axes: tuple[str, ...], duration_s: float) -> None:
    """The profile's checks of ``trajectory`` against ``controller.axes`` and ``mission.duration_s`` (errors at
    ``trajectory.*``): a reference on each driven axis and none elsewhere, moves that end within the mission."""
    if trajectory.plane is not None and ("x" not in axes or "y" not in axes):
        fail(f"a plane path drives x and y: put both in controller.axes ({', '.join(axes)})", "trajectory", "plane")
    for a, ref in trajectory.items():
        if a not in axes:
            fail(f"axis {a} is not in controller.axes ({', '.join(axes)}): nothing would follow it", "trajectory", a)
        if isinstance(ref, MoveRef) and ref.duration_s > duration_s:
            fail(f"{ref.duration_s:g} s is longer than mission.duration_s ({duration_s:g} s)",
                 "trajectory", a, "duration_s")
    for a in axes:
        if getattr(trajectory, a) is None and not (trajectory.plane is not None and a in ("x", "y")):
            fail(f"missing: {a} is in controller.axes, so it needs a trajectory", "trajectory", a)
