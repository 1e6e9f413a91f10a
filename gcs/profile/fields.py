"""Value types of the profile: pydantic ``Annotated`` types whose errors read like ours.

Each check raises one :class:`PydanticCustomError` of type ``"profile"`` whose message is
the whole problem ("expected a positive number, got -3") and whose ``ctx["at"]`` is the key
path below the checked value (an axis, an index). YAML input is validated with
``context={"yaml": True, ...}``: only then are ``_deg`` keys read as degrees, unknown keys
rejected with a hint and the controller's axes used for per-axis checks. Constructing a
class in Python (no context) checks each value alone.
"""

from __future__ import annotations

import difflib
import math
from collections.abc import Callable, Iterable, Iterator, Mapping
from typing import Annotated, Any, ClassVar, NoReturn

from pydantic import BeforeValidator, ConfigDict, PlainSerializer, ValidationInfo, model_validator
from pydantic_core import ArgsKwargs, PydanticCustomError

from gcs.control import DOF as AXES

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


def _range_text(low: float | None, high: float | None, low_open: bool, high_open: bool) -> str:
    if high is None:
        if low is None:
            return "a number"
        return "a positive number" if low == 0 and low_open else f"a number {'>' if low_open else '>='} {fmt(low)}"
    if low is None:
        return f"a number {'<' if high_open else '<='} {fmt(high)}"
    return f"a number in {'(' if low_open else '['}{fmt(low)}, {fmt(high)}{')' if high_open else ']'}"


def real(value: Any, low: float | None = None, high: float | None = None, *, low_open: bool = False,
         high_open: bool = False, allow_inf: bool = False, expected: str | None = None, at: KeyPath = ()) -> float:
    """A real number (not bool, not NaN; inf only if allowed), optionally range-checked."""
    what = expected or _range_text(low, high, low_open, high_open)
    ok = isinstance(value, (int, float)) and not isinstance(value, bool)
    x = float(value) if ok else math.nan
    if (math.isnan(x) or (math.isinf(x) and not allow_inf)
            or (low is not None and (x < low or (low_open and x == low)))
            or (high is not None and (x > high or (high_open and x == high)))):
        fail(f"expected {what}, got {show(value)}", *at)
    return x


def number(low: float | None = None, high: float | None = None, *, low_open: bool = False, high_open: bool = False,
           allow_inf: bool = False, expected: str | None = None) -> BeforeValidator:
    def check(value: Any) -> float:
        return real(value, low, high, low_open=low_open, high_open=high_open, allow_inf=allow_inf, expected=expected)

    return BeforeValidator(check)


def whole(value: Any, low: int, high: int | None = None) -> int:
    what = f"an integer in {low}..{high}" if high is not None else f"an integer >= {low}"
    if isinstance(value, bool) or not isinstance(value, int) or value < low or (high is not None and value > high):
        fail(f"expected {what}, got {show(value)}")
    return value


def integer(low: int, high: int | None = None) -> BeforeValidator:
    return BeforeValidator(lambda value: whole(value, low, high))


def _flag(value: Any) -> bool:
    if not isinstance(value, bool):
        fail(f"expected true or false, got {show(value)}")
    return value


def text(value: Any, nonempty: bool) -> str:
    if not isinstance(value, str):
        fail(f"expected a string, got {show(value)}")
    if nonempty and not value.strip():
        fail("expected a non-empty string")
    return value


def string(nonempty: bool) -> BeforeValidator:
    return BeforeValidator(lambda value: text(value, nonempty))


def pick(value: Any, options: tuple[str, ...], *at: str | int) -> str:
    """``value`` if it is one of ``options``, else the error (with a did-you-mean)."""
    if not isinstance(value, str) or value not in options:
        hint = did_you_mean(value, options) if isinstance(value, str) else ""
        fail(f"expected one of {', '.join(options)}, got {show(value)}{hint}", *at)
    return value


def choice(options: tuple[str, ...]) -> BeforeValidator:
    return BeforeValidator(lambda value: pick(value, options))


Real = Annotated[float, number()]
Positive = Annotated[float, number(0.0, low_open=True)]
PositiveInf = Annotated[float, number(0.0, low_open=True, allow_inf=True)]
NonNeg = Annotated[float, number(0.0)]
Flag = Annotated[bool, BeforeValidator(_flag)]
Pair = tuple[float, float]


def pair(value: Any) -> Pair:
    if not isinstance(value, (list, tuple)) or len(value) != 2:
        fail(f"expected [x_m, y_m], got {show(value)}")
    return (real(value[0], at=(0,)), real(value[1], at=(1,)))


XY = Annotated[Pair, BeforeValidator(pair)]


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

    def one(v: Any, at: KeyPath) -> float:
        return real(v, 0.0, low_open=positive, allow_inf=allow_inf, at=at)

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


# --- sections ----------------------------------------------------------------------------


class Section:
    """Base of every profile section: in YAML mode a null section is empty, anything but a
    mapping is refused, unknown keys get the list of known ones (or a hint), ``*_deg`` keys
    become ``*_rad`` fields in radians, and :attr:`yaml_defaults` stand in for absent keys."""

    yaml_hints: ClassVar[dict[str, str]] = {}
    yaml_defaults: ClassVar[dict[str, Default]] = {}

    @classmethod
    def yaml_keys(cls) -> list[str]:
        names = [n for n in getattr(cls, "__dataclass_fields__", {}) if n != "source" and not n.startswith("yaml_")]
        return [n[:-4] + "_deg" if n.endswith("_rad") else n for n in names]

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
