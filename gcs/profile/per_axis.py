"""Per-axis values: a number or ``{axis: number}`` in YAML (a 6-sequence from Python), stored as a 6-tuple in DOF
order, written back as one number when all six are equal, else the non-zero axes.

The field's own check (:class:`PerAxis`, an annotated type) sees the value only: its shape and sign. Which axes
must be given depends on ``controller.axes``, a sibling, so the section that holds both checks it afterwards with
:func:`resolve`: until then a YAML value is a :class:`Given` (the tuple, filled, plus which axes were written).
"""

from __future__ import annotations

import dataclasses
import functools
from collections.abc import Iterator, Mapping
from typing import Annotated, Any

import annotated_types
from pydantic import Field, PlainSerializer, PlainValidator, TypeAdapter, ValidationError, ValidationInfo

from gcs.profile.types import AXES, KeyPath, NonNeg, Positive, PositiveInf, Vec6, did_you_mean, fail, from_yaml, show

__all__ = ["PerAxis", "Gain", "Given", "default", "vec", "resolve"]


def vec(values: Mapping[str, float], fill: float = 0.0) -> Vec6:
    """Per-axis tuple from {axis: value}, the others ``fill`` (DOF order)."""
    a = [float(values.get(name, fill)) for name in AXES]
    return (a[0], a[1], a[2], a[3], a[4], a[5])


class Default(dict[str, float]):
    """A per-axis default as written (``{z: 80, roll: 10, yaw: 10}``)."""


def default(**axes: float) -> Any:
    """A per-axis field's default, stated once (checked against ``controller.axes`` like a value written)."""
    return Field(default_factory=lambda: Default(axes), validate_default=True)


class Given(tuple[float, ...]):
    """A YAML per-axis value before :func:`resolve`: the 6-tuple with unwritten axes ``spec.fill``, the axes
    written (``given``: {axis: value}) and the value as written (``raw``, for errors)."""
    spec: PerAxis
    given: dict[str, float]
    raw: Any

    def __new__(cls, spec: PerAxis, given: dict[str, float], raw: Any) -> Given:
        self = super().__new__(cls, vec(given, spec.fill))
        self.spec, self.given, self.raw = spec, given, raw
        return self


def _dump(v: Vec6) -> float | dict[str, float]:
    return v[0] if all(x == v[0] for x in v) else {a: x for a, x in zip(AXES, v, strict=True) if x}


@dataclasses.dataclass(frozen=True)
class PerAxis(annotated_types.GroupedMetadata):
    """The per-axis type, ``Annotated[Vec6, PerAxis(...)]``. ``positive=False`` (gains): >= 0; once resolved,
    missing and undriven axes 0 and, where the axis is needed, > 0 on the driven ones. ``positive=True`` (limits,
    rates, widths): > 0; once resolved, every driven axis given where needed, the others ``fill``. ``needed``: the
    default of :func:`resolve`'s per-field ``needs``; ``why`` ends a driven axis' error."""
    positive: bool
    fill: float = 0.0
    allow_inf: bool = False
    why: str = ""
    needed: bool = True

    def __iter__(self) -> Iterator[object]:  # what Annotated[Vec6, PerAxis(...)] means to pydantic
        yield PlainValidator(self.check)
        yield PlainSerializer(_dump)

    @functools.cached_property
    def scalar(self) -> TypeAdapter[float]:
        return TypeAdapter(PositiveInf if self.allow_inf else Positive if self.positive else NonNeg)

    def one(self, value: Any, at: KeyPath) -> float:
        try:
            return float(self.scalar.validate_python(value))
        except ValidationError as err:
            fail(err.errors()[0]["msg"], *at)

    def check(self, value: Any, info: ValidationInfo) -> Vec6 | Given:
        """The value's own check: a plain tuple from Python, a :class:`Given` from YAML."""
        yaml = from_yaml(info)
        if isinstance(value, (list, tuple)) and len(value) == 6 and not yaml:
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
        if not yaml:
            return vec(given, self.fill)
        return Given(self, given, value)

    def for_axes(self, v: Given, axes: tuple[str, ...], needs: bool, at: KeyPath) -> Vec6:
        """``v`` checked against the driven ``axes``; errors at ``at`` (the field's key path)."""
        for a in axes if needs else ():
            if a not in v.given:
                extra = "" if self.positive else " (missing axes are 0)"
                note = " (the default covers z, roll and yaw only)" if isinstance(v.raw, Default) else ""
                fail(f"missing: {a} is in controller.axes, so it needs a positive value{extra}{self.why}{note}",
                     *at, a)
            if not v.given[a] > 0:
                mapping = isinstance(v.raw, Mapping)
                fail(f"expected a positive number on controlled axis {a}, got {show(v.raw[a] if mapping else v.raw)}"
                     f"{self.why}", *at, *((a,) if mapping else ()))
        return vec(v.given, self.fill) if self.positive else vec({a: x for a, x in v.given.items() if a in axes})


Gain = Annotated[Vec6, PerAxis(False, needed=False)]


def resolve(section: Any, axes: tuple[str, ...], at: KeyPath, needs: Mapping[str, bool] | None = None) -> None:
    """Check ``section``'s YAML per-axis fields against the driven ``axes`` (``needs``: per field, whether the
    driven axes need a value, default the type's ``needed``) and store them as plain tuples. A frozen section is
    changed here once, by the model validator that finishes it."""
    for f in dataclasses.fields(section):
        if isinstance(v := getattr(section, f.name), Given):
            need = (needs or {}).get(f.name, v.spec.needed)
            object.__setattr__(section, f.name, v.spec.for_axes(v, axes, need, (*at, f.name)))
