"""``--vary KEY=V1,V2,...``: the values a study varies, and their grid.

Each value is read exactly as ``--set KEY=VALUE`` reads it (:func:`gcs.profile.parse_overrides`:
a YAML scalar or flow collection; commas inside ``{...}`` or ``[...]`` do not split) and
every combination is validated by loading the profile with it (:func:`plan_grid`), so a bad
key or value is one line before anything runs. ``xF`` is relative: F times the profile's own
value at KEY (``sim.vehicle.mass=x0.8,x1.2`` on a 11.5 kg vehicle flies 9.2 and 13.8 kg);
only a number can be scaled. Pure except :func:`plan_grid` reading the profiles.
"""

from __future__ import annotations

import itertools
import math
import re
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

from gcs.errors import UsageError

if TYPE_CHECKING:
    from gcs.profile import Profile
    from gcs.profile.plant import Plant

__all__ = ["Vary", "Relative", "parse_vary", "resolve", "combinations", "plan_grid", "GridPoint"]

_RELATIVE = re.compile(r"^x([-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?)$")


@dataclass(frozen=True)
class Relative:
    """``xF``: ``factor`` times the profile's value at the key."""

    factor: float
    text: str


@dataclass(frozen=True)
class Vary:
    """One ``--vary``: a dotted key and its values (each a YAML value or a :class:`Relative`)."""

    key: str
    values: tuple[Any, ...]


def _split_top(text: str) -> list[str]:
    """Split on commas outside ``{}`` and ``[]``."""
    out, depth, cur = [], 0, ""
    for ch in text:
        if ch in "{[":
            depth += 1
        elif ch in "}]":
            depth -= 1
        if ch == "," and depth == 0:
            out.append(cur)
            cur = ""
        else:
            cur += ch
    out.append(cur)
    return [s.strip() for s in out]


def parse_vary(item: str) -> Vary:
    """``"KEY=V1,V2"`` -> :class:`Vary`.

    Raises
    ------
    gcs.errors.UsageError
        No ``=``, no values, an empty value, a repeated value, or a value ``--set`` cannot read.
    """
    from gcs.profile import parse_overrides

    key, sep, text = str(item).partition("=")
    key = key.strip()
    if not sep or not key or not text.strip():
        raise UsageError(f"--vary: expected KEY=V1,V2,... (e.g. sim.vehicle.mass=x0.8,x1.2), got {item!r}")
    values: list[Any] = []
    for part in _split_top(text):
        if not part:
            raise UsageError(f"--vary {key}: an empty value in {text!r}")
        m = _RELATIVE.match(part)
        if m:
            v: Any = Relative(float(m.group(1)), part)
            if not math.isfinite(v.factor):
                raise UsageError(f"--vary {key}: {part}: the factor must be a finite number")
        else:
            try:
                v = parse_overrides([f"{key}={part}"])[key]
            except ValueError as exc:
                raise UsageError(f"--vary: {exc}") from None
        if v in values:
            raise UsageError(f"--vary {key}: {part} is given twice")
        values.append(v)
    return Vary(key, tuple(values))


def _at(data: Mapping[str, Any], key: str) -> Any:
    node: Any = data
    for part in key.split("."):
        if not isinstance(node, Mapping) or part not in node:
            return None
        node = node[part]
    return node


def resolve(vary: Vary, profile: Profile, where: str) -> tuple[Any, ...]:
    """``vary``'s values with every :class:`Relative` turned into a number from ``profile``
    (the value as YAML writes it: degrees on ``_deg`` keys); ``where`` names the profile.

    Raises
    ------
    gcs.errors.UsageError
        A relative value at a key that does not hold a number in ``profile``.
    """
    if not any(isinstance(v, Relative) for v in vary.values):
        return vary.values
    from gcs.profile import profile_to_dict

    base = _at(profile_to_dict(profile), vary.key)
    if isinstance(base, bool) or not isinstance(base, (int, float)) or not math.isfinite(base):
        hint = " (name one axis, e.g. KEY.z=x0.8)" if isinstance(base, Mapping) else ""
        raise UsageError(f"--vary {vary.key}: a relative value (x0.8) scales a number, and {where} has "
                         f"{'no value' if base is None else repr(base)} at {vary.key}{hint}")
    # 12 significant digits: 11.5 x 0.8 is 9.2, not 9.200000000000001
    return tuple(float(f"{float(base) * v.factor:.12g}") if isinstance(v, Relative) else v for v in vary.values)


def combinations(values: Sequence[tuple[str, Sequence[Any]]]) -> list[tuple[tuple[str, Any], ...]]:
    """Every combination of the keys' values, the first key slowest:
    ``[("a", [1, 2]), ("b", [3])]`` -> ``[(("a", 1), ("b", 3)), (("a", 2), ("b", 3))]``;
    no keys: one empty combination."""
    keys = [k for k, _ in values]
    return [tuple(zip(keys, combo, strict=True)) for combo in itertools.product(*[list(v) for _, v in values])]


@dataclass(frozen=True)
class GridPoint:
    """One validated combination of one profile file, for one seed."""

    path: str
    profile: Profile
    params: tuple[tuple[str, Any], ...]
    index: int  #: the combination's number within its profile (0-based)
    seed: int


def plan_grid(paths: Sequence[str], varies: Sequence[Vary], seeds: Sequence[int],
              sets: Mapping[str, Any] | None = None, plant: Plant | None = None) -> list[GridPoint]:
    """Every profile x combination x seed, each loaded (validated) flying ``plant`` (if any) with
    ``sets``, the combination's values and ``sim.seed`` over it; in that order (profile slowest,
    seed fastest). A relative value scales the plant's number where the plant sets the key.

    Raises
    ------
    gcs.errors.ProfileError
        A combination that does not load (the message names the file and the key).
    gcs.errors.UsageError
        A key given to ``--vary`` twice, or a relative value that cannot be resolved.
    """
    from gcs.profile import load_with_plant

    keys = [v.key for v in varies]
    dup = {k for k in keys if keys.count(k) > 1}
    if dup:
        raise UsageError(f"--vary {sorted(dup)[0]} is given twice: give all its values in one --vary")
    clash = sorted(set(keys) & set(sets or {}))
    if clash:
        raise UsageError(f"{clash[0]} is both set (--set) and varied (--vary)")
    out: list[GridPoint] = []
    for path in paths:
        base = load_with_plant(path, plant, sets)
        combos = combinations([(v.key, resolve(v, base, path)) for v in varies])
        for i, combo in enumerate(combos):
            for seed in seeds:
                prof = load_with_plant(path, plant, {**(sets or {}), **dict(combo), "sim.seed": seed})
                out.append(GridPoint(str(path), prof, combo, i, seed))
    return out
