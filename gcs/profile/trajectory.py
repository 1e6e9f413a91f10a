"""``trajectory:`` — one reference per driven axis, a discriminated union on ``type``.

Values are m on x, y, z and rad on roll, pitch, yaw. In YAML the angle-axis values are
written in degrees with ``_deg`` (``offset_deg``); they are checked as written, then
converted, so an error shows the number the user wrote.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable
from typing import Annotated, Any, Literal, Self

from pydantic import BeforeValidator, Field, ValidationInfo, field_validator, model_validator
from pydantic.dataclasses import dataclass

from gcs.profile.fields import (
    ANGLE_AXES,
    AXES,
    CONFIG,
    XY,
    Flag,
    Positive,
    Real,
    Section,
    ctx,
    fail,
    fmt,
    integer,
    pick,
    real,
    show,
    yaml_mode,
)

TRAJECTORY_TYPES = ("constant", "sinusoid", "move", "waypoints", "along_path")
PLANE_TYPES = ("circle", "lawnmower")
#: per type, the keys in the axis's unit (``_deg`` on angle axes) and the other keys
UNIT_KEYS = {"constant": ("value",), "sinusoid": ("offset", "amplitude"), "move": ("target",),
              "waypoints": ("points",), "along_path": ()}
_OTHER_KEYS = {"constant": (), "sinusoid": ("period_s", "phase_deg"), "move": ("duration_s",),
               "waypoints": (), "along_path": ("offset_deg",)}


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
    amplitude: Annotated[float, BeforeValidator(lambda v: real(v, 0.0))]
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

def _points(value: Any) -> tuple[tuple[float, float], ...]:
    if not isinstance(value, (list, tuple)):
        fail(f"expected a list of [t_s, value] pairs, got {show(value)}")
    if len(value) < 2:
        fail("expected at least two [t_s, value] points (use type: constant for one value)")
    out: list[tuple[float, float]] = []
    for i, p in enumerate(value):
        if not isinstance(p, (list, tuple)) or len(p) != 2:
            fail(f"expected a [t_s, value] pair, got {show(p)}", i)
        t, v = real(p[0], 0.0, at=(i, 0)), real(p[1], at=(i, 1))
        if out and t <= out[-1][0]:
            fail(f"times must be strictly increasing, got {show(p[0])} after {fmt(out[-1][0])}", i, 0)
        out.append((t, v))
    return tuple(out)


@dataclass(frozen=True, config=CONFIG)
class WaypointsRef(_Tagged):
    """``{type: waypoints, points | points_deg: [[t_s, value], ...]}`` — at least two points,
    times >= 0 s after the controller starts, strictly increasing."""

    points: Annotated[tuple[tuple[float, float], ...], BeforeValidator(_points)]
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
    legs: Annotated[int, integer(1, 1000)]
    speed_mps: Positive
    origin: XY = (0.0, 0.0)
    turn_s: Positive = 5.0
    type: Literal["lawnmower"] = "lawnmower"


Reference = ConstantRef | SinusoidRef | MoveRef | WaypointsRef | AlongPathRef
TrajectoryRef = Annotated[Reference, Field(discriminator="type")]
PlaneRef = Annotated[CircleRef | LawnmowerRef, Field(discriminator="type")]


def _yaml_ref(raw: Any, axis: str) -> dict[str, Any]:
    """Check a reference's keys as written for ``axis``; angle-unit keys lose ``_deg``."""
    if not isinstance(raw, dict):
        fail(f"expected a mapping with a type ({', '.join(TRAJECTORY_TYPES)}), got {show(raw)}", axis)
    if "type" not in raw:
        fail(f"required key is missing (one of {', '.join(TRAJECTORY_TYPES)})", axis, "type")
    kind = pick(raw["type"], TRAJECTORY_TYPES, axis, "type")
    angle = axis in ANGLE_AXES
    unit = [k + "_deg" if angle else k for k in UNIT_KEYS[kind]]
    allowed = ["type", *unit, *_OTHER_KEYS[kind]]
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


def to_degrees(ref: dict[str, Any], deg: Callable[[float], float]) -> dict[str, Any]:
    """A dumped angle-axis reference with its values back in degrees (``deg``) on ``_deg`` keys."""
    out: dict[str, Any] = {}
    for key, value in ref.items():
        if key in UNIT_KEYS[ref["type"]]:
            out[key + "_deg"] = [[t, deg(v)] for t, v in value] if key == "points" else deg(value)
        else:
            out[key] = value
    return out
