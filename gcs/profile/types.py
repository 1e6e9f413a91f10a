"""The profile's one validation mechanism: its value types, its error, and the :class:`Section` base.

Every check is a pydantic annotated type or a model validator. A check that fails raises :func:`fail`: a
:class:`PydanticCustomError` whose message is the whole problem, worded, and whose ``ctx["at"]`` is the key path
below the validated value (``gcs.profile.yaml_io`` puts the file, the path and the line around it). A check that
needs another field is a model validator of the smallest section that holds both, reading them from the model
(``self``), never from the validation context: the context says only how the input came (``yaml``: as YAML gives
it; ``source``: the file), so no check depends on the order in which fields are validated.
"""

from __future__ import annotations

import difflib
import math
from collections.abc import Callable, Iterable, Mapping
from typing import Annotated, Any, NoReturn

from pydantic import AfterValidator, ConfigDict, Field, ValidationError, ValidationInfo, WrapValidator, model_validator
from pydantic_core import ArgsKwargs, PydanticCustomError

from gcs.control import DOF as AXES

ANGLE_AXES = AXES[3:]
Vec6 = tuple[float, float, float, float, float, float]
KeyPath = tuple[str | int, ...]
CONFIG = ConfigDict(extra="forbid")
ERROR_KIND = "profile"  #: the type of every :func:`fail` error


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
    raise PydanticCustomError(ERROR_KIND, "{problem}", {"problem": problem, "at": at})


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


def from_yaml(info: ValidationInfo) -> bool:
    """Whether the input is YAML data (``_deg`` keys, unknown keys refused) rather than Python values."""
    return isinstance(info.context, dict) and bool(info.context.get("yaml"))


def expect(what: str) -> WrapValidator:
    """pydantic's (strict) check of the type under it, worded "expected <what>, got <value>" unless worded already."""

    def wrap(value: Any, handler: Callable[[Any], Any]) -> Any:
        try:
            return handler(value)
        except ValidationError as err:
            if all(e["type"] == ERROR_KIND for e in err.errors()):
                raise
            fail(f"expected {what}, got {show(value)}")
    return WrapValidator(wrap)


STRICT = Field(strict=True)
Real = Annotated[float, STRICT, Field(allow_inf_nan=False), expect("a number")]
Positive = Annotated[float, STRICT, Field(gt=0, allow_inf_nan=False), expect("a positive number")]
PositiveInf = Annotated[float, STRICT, Field(gt=0), expect("a positive number")]
NonNeg = Annotated[float, STRICT, Field(ge=0, allow_inf_nan=False), expect("a number >= 0")]
SysId = Annotated[int, STRICT, Field(ge=1, le=255), expect("an integer in 1..255")]
Flag = Annotated[bool, STRICT, expect("true or false")]
Text = Annotated[str, STRICT, expect("a string")]
NonEmpty = Annotated[Text, AfterValidator(lambda v: v if v.strip() else fail("expected a non-empty string"))]
XY = Annotated[tuple[Real, Real], expect("[x_m, y_m]")]
Voltage = Annotated[float, STRICT, Field(ge=12, le=16), expect("a voltage in [12, 16] V (the T200 tables' range)")]


def radians(key: str, value: Any) -> tuple[str, Any]:
    """``(x_deg, degrees)`` as ``(x_rad, radians)`` (a wrong value unchanged, for its error)."""
    ok = isinstance(value, (int, float)) and not isinstance(value, bool)
    return key[:-4] + "_rad", math.radians(value) if ok else value


def thaw(value: Any) -> Any:
    """Plain data: mappings to dicts, tuples to lists (what ``yaml.safe_dump`` writes)."""
    if isinstance(value, Mapping):
        return {k: thaw(v) for k, v in value.items()}
    return [thaw(v) for v in value] if isinstance(value, (list, tuple)) else value


def unknown_key(key: str, keys: Iterable[str], hint: str | None = None) -> NoReturn:
    """Refuse ``key``, listing the ``keys`` a section has (as written) and a hint (default: did you mean)."""
    keys = list(keys)
    fail(f"unknown key (expected one of: {', '.join(keys)}){did_you_mean(key, keys) if hint is None else hint}", key)


def written_keys(names: Iterable[str]) -> dict[str, str]:
    """{key as YAML writes it: field name}: ``*_rad`` fields as ``*_deg``, the ``type`` tag first."""
    names = sorted((n for n in names if n != "source"), key="type".__ne__)
    return {n[:-4] + "_deg" if n.endswith("_rad") else n: n for n in names}


def as_fields(data: Any, keys: Mapping[str, str]) -> dict[str, Any]:
    """A section's YAML mapping with its keys as ``keys`` names them (``{as written: field}``): null is empty, a
    non-mapping or a key not in ``keys`` refused, ``*_deg`` values in radians under their ``*_rad`` fields."""
    if data is None:
        data = {}
    if not isinstance(data, Mapping):
        fail(f"expected a mapping, got {show(data)}")
    for key in data:
        if not isinstance(key, str):
            fail(f"keys must be strings, got {show(key)}", str(key))
        if key not in keys:
            deg = key[:-4] + "_deg"
            unknown_key(key, keys, f"; write {deg} (degrees)" if key.endswith("_rad") and deg in keys else None)
    return dict(radians(k, v) if keys[k].endswith("_rad") and k.endswith("_deg") else (keys[k], v)
                for k, v in data.items())


class Section:
    """Base of every section: YAML input goes through :func:`as_fields` with the section's :func:`written_keys`
    (Python values, and a section built already, are taken as they are)."""

    @model_validator(mode="before")
    @classmethod
    def _from_yaml(cls, data: Any, info: ValidationInfo) -> Any:
        if not from_yaml(info) or isinstance(data, (cls, ArgsKwargs)):
            return data
        return as_fields(data, written_keys(getattr(cls, "__dataclass_fields__", {})))
