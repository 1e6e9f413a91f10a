"""The simulator parameters' validation: value types, their one error, and the :class:`Params` base.

The same mechanism as the app's profile (written again here: the simulator stands alone): every check is a
pydantic annotated type or a model validator, and a failed check raises one :class:`PydanticCustomError` of type
:data:`ERROR_KIND` whose message is the whole problem, worded, the value shown as YAML writes it, with the key
path below the checked value in ``ctx["at"]``. Whoever reads the error (:meth:`Params.from_dict`, the app's
profile) prints the message at ``loc + at`` and words nothing.
"""

from __future__ import annotations

import difflib
import math
from collections.abc import Callable, Mapping
from typing import Annotated, Any, Self

from pydantic import BeforeValidator, ValidationError, model_validator
from pydantic_core import ArgsKwargs, ErrorDetails, PydanticCustomError

__all__ = ["ERROR_KIND", "Params", "error_location", "expected", "Number", "Positive", "NonNegative", "NonPositive",
           "PositiveOrNone", "Fraction", "Count", "BatteryVoltage", "sequence"]

ERROR_KIND = "sim_param"  #: the type of every error of these types


def shown(value: object) -> str:
    """``value`` as YAML writes it (null, true, .inf, a string quoted), for the one line of an error."""
    if value is None or isinstance(value, bool):
        return {None: "null", True: "true", False: "false"}[value]
    if isinstance(value, float) and not math.isfinite(value):
        return ".nan" if math.isnan(value) else (".inf" if value > 0 else "-.inf")
    if isinstance(value, Mapping):
        return "a mapping"
    if isinstance(value, (list, tuple)):
        return f"a list of {len(value)} item{'' if len(value) == 1 else 's'}"
    text = repr(value)
    return text if len(text) <= 50 else text[:47] + ("...'" if isinstance(value, str) else "...")


def expected(what: str, value: object, at: tuple[str | int, ...] = ()) -> PydanticCustomError:
    """The error: "expected <what>, got <value>" at ``at`` below the checked value (a vector of numbers shown
    whole, as ``[x, y, z]``)."""
    vector = isinstance(value, tuple) and all(isinstance(v, float) for v in value)
    got = f"[{', '.join(f'{v:g}' for v in value)}]" if isinstance(value, tuple) and vector else shown(value)
    return PydanticCustomError(ERROR_KIND, "expected {what}, got {got}", {"what": what, "got": got, "at": at})


def error_location(err: ErrorDetails) -> tuple[str | int, ...]:
    """Key path of a validation error: pydantic's ``loc`` plus the ``at`` of these errors."""
    return tuple(err["loc"]) + tuple(err.get("ctx", {}).get("at", ()))


def _real(value: object) -> float | None:
    """``value`` as a float if it is a finite int or float (not a bool), else None."""
    if isinstance(value, (int, float)) and not isinstance(value, bool) and math.isfinite(value):
        return float(value)
    return None


def _number(pred: Callable[[float], bool], what: str, none: bool = False) -> BeforeValidator:
    """A finite number (not a bool) for which ``pred`` holds; with ``none``, null too."""
    def check(value: object) -> float | None:
        if none and value is None:
            return None
        x = _real(value)
        if x is None or not pred(x):
            raise expected(what, value)
        return x

    return BeforeValidator(check)


def sequence(n: int, what: str) -> BeforeValidator:
    """A list or tuple of exactly ``n`` items (the items are checked by their own type)."""

    def check(value: object) -> tuple[object, ...]:
        if not isinstance(value, (list, tuple)) or len(value) != n:
            raise expected(what, value)
        return tuple(value)

    return BeforeValidator(check)


def _count(value: object) -> int:
    if isinstance(value, bool) or not isinstance(value, int) or value < 0:
        raise expected("an integer >= 0", value)
    return value


Number = Annotated[float, _number(lambda v: True, "a number")]
Positive = Annotated[float, _number(lambda v: v > 0, "a positive number")]
NonNegative = Annotated[float, _number(lambda v: v >= 0, "a non-negative number")]
NonPositive = Annotated[float, _number(lambda v: v <= 0, "a non-positive number (Fossen's hydrodynamic derivatives)")]
PositiveOrNone = Annotated[float | None, _number(lambda v: v > 0, "a positive number or null", none=True)]
Fraction = Annotated[float, _number(lambda v: 0.0 <= v <= 1.0, "a number in [0, 1]")]
Count = Annotated[int, BeforeValidator(_count)]
BatteryVoltage = Annotated[float, _number(lambda v: 12.0 <= v <= 16.0,
                                          "a voltage in [12, 16] V (the T200 tables' range)")]


class Params:
    """Base: an unknown key is refused with the known ones; :meth:`from_dict` is the one-line entry."""

    @model_validator(mode="before")
    @classmethod
    def _known_keys(cls, data: Any) -> Any:
        keys = data.kwargs or {} if isinstance(data, ArgsKwargs) else data
        if isinstance(keys, dict):
            known = list(getattr(cls, "__dataclass_fields__", {}))  # the subclasses are dataclasses
            for key in keys:
                if key not in known:
                    close = difflib.get_close_matches(str(key), known, n=1, cutoff=0.6)
                    hint = f"; did you mean {close[0]!r}?" if close else ""
                    raise PydanticCustomError(ERROR_KIND, "unknown key (expected one of: {known}){hint}",
                                              {"known": ", ".join(sorted(known)), "hint": hint, "at": (key,)})
        return data

    @classmethod
    def from_dict(cls, d: object, path: str = "") -> Self:
        """Build from a mapping (absent keys keep their defaults); ``ValueError`` naming
        ``path.key`` and what was expected on the first bad key or value."""
        if not isinstance(d, dict):
            raise ValueError(f"{path or '<root>'}: expected a mapping, got {shown(d)}")
        try:
            return cls(**d)
        except ValidationError as exc:
            err = exc.errors()[0]
            where = path
            for part in error_location(err):
                where += f"[{part}]" if isinstance(part, int) else ("." if where else "") + str(part)
            raise ValueError(f"{where}: {err['msg']}") from None
