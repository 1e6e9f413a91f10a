"""Operator edits to a profile, validated by the profile parser itself.

Every edit the TUI offers (controller, differentiator, t_b, gains, any ``key=value``) goes
the same way: :func:`gcs.profile.profile_to_dict` of the current profile, the edit applied
to that plain data, then :func:`gcs.profile.parse_profile`. A refused edit raises
:class:`EditRefused` whose ``reason`` is one line to show next to the input; the caller
keeps its old profile, so a bad value can never replace a good one.

Pure: no I/O, no clock.
"""

from __future__ import annotations

import math
import re
from typing import Any

import yaml

from gcs.profile import AXES, Profile, ProfileError, parse_profile, profile_to_dict

__all__ = ["parse_target",
    "CONTROLLER_LABELS",
    "DIFFERENTIATORS",
    "label",
    "EditRefused",
    "parse_value",
    "parse_assignments",
    "with_values",
    "with_tb",
    "with_controller",
    "with_differentiator",
    "with_assignments",
]

#: Controller type -> the name shown to the operator.
CONTROLLER_LABELS = {"pid": "PID", "asmc": "ASMC", "smcft": "SMC-FT"}
DIFFERENTIATORS = ("levant", "euler")

def label(ctype: str) -> str:
    """The operator's name for a controller type (the type itself if it is a new one)."""
    return CONTROLLER_LABELS.get(ctype, ctype)


#: Top-level profile sections; an assignment path not starting with one is under ``controller``.
_SECTIONS = frozenset(
    ("name", "description", "connection", "output", "loop", "controller", "differentiator",
     "trajectory", "mission", "safety", "logging", "sim")
)


class EditRefused(ValueError):
    """An edit the profile rules refuse; ``reason`` is one line for the operator."""

    def __init__(self, reason: str) -> None:
        super().__init__(reason)
        self.reason = reason


def _reason(err: ProfileError) -> str:
    # The file name is noise next to an input box: keep "key.path: problem".
    return f"{err.key_path}: {err.problem}" if err.key_path else err.problem


def parse_value(text: str) -> Any:
    """A typed value: an int or float when it reads as one, else a YAML scalar (``sat``, ``true``)."""
    text = text.strip()
    for kind in (int, float):  # "-3" stays -3 in the refusal text, not -3.0
        try:
            return kind(text)
        except ValueError:
            pass
    try:
        return yaml.safe_load(text)
    except yaml.YAMLError:
        return text


def _put(data: dict, path: tuple[str, ...], value: Any) -> None:
    node: Any = data
    for i, part in enumerate(path[:-1]):
        child = node.get(part)
        nxt = path[i + 1]
        if isinstance(child, (int, float)) and not isinstance(child, bool) and nxt in AXES:
            # A per-axis value written as one number for all six axes: spell it out so one
            # axis can change (the parser reads both forms the same).
            child = dict.fromkeys(AXES, child)
            node[part] = child
        elif child is None:
            child = node[part] = {}
        if not isinstance(child, dict):
            raise EditRefused(f"{'.'.join(path[: i + 1])} is {child!r}, not a mapping: cannot set {'.'.join(path)}")
        node = child
    node[path[-1]] = value


def with_values(profile: Profile, values: dict[tuple[str, ...], Any]) -> Profile:
    """The profile with ``values`` (key path -> value) set, validated; raises :class:`EditRefused`."""
    data = profile_to_dict(profile)
    for path, value in values.items():
        _put(data, path, value)
    try:
        return parse_profile(data, source=profile.source or "<tui>")
    except ProfileError as err:
        raise EditRefused(_reason(err)) from None


def with_tb(profile: Profile, text: str) -> Profile:
    """SMC-FT convergence time t_b (s) as typed.

    Parameters
    ----------
    profile : Profile
    text : str
        What the operator typed, e.g. ``"5"``.

    Raises
    ------
    EditRefused
        Empty, not a number, <= 0, shorter than two loop periods, longer than the mission,
        or the controller is not SMC-FT.
    """
    if not text.strip():
        raise EditRefused("type t_b in seconds, e.g. 5")
    if profile.controller.type != "smcft":
        raise EditRefused(f"t_b is only used by SMC-FT; the controller is {label(profile.controller.type)}")
    value = parse_value(text)
    if isinstance(value, float) and not math.isfinite(value):
        raise EditRefused(f"controller.t_b_s: expected a finite number of seconds, got {text.strip()}")
    return with_values(profile, {("controller", "t_b_s"): value})


def with_controller(profile: Profile, ctype: str, tb_s: float | None = None) -> Profile:
    """The profile flying controller ``ctype`` ("pid", "asmc", "smcft").

    Gains the new law needs and the profile lacks are not invented, with one exception:
    ASMC's constant slope alpha (eq. 36) defaults to the SMC-FT slope after t_b
    (``tbg.alpha_c``), the value the predefined-time law settles to. A missing ``pid`` or
    ``smc`` section is refused with the parser's reason.

    Parameters
    ----------
    tb_s : float, optional
        t_b (s) when switching to SMC-FT (default: the profile's, else 5 s capped at the
        mission duration).
    """
    if ctype not in CONTROLLER_LABELS:
        raise EditRefused(f"unknown controller {ctype!r} (one of {', '.join(CONTROLLER_LABELS)})")
    c = profile.controller
    values: dict[tuple[str, ...], Any] = {("controller", "type"): ctype}
    if ctype == "smcft":
        tb = tb_s if tb_s is not None else c.t_b_s
        values[("controller", "t_b_s")] = tb if tb is not None else min(5.0, profile.mission.duration_s)
    else:
        values[("controller", "t_b_s")] = None
    if ctype == "asmc" and c.smc is not None and c.smc.alpha is None:
        values[("controller", "smc", "alpha")] = {a: v for a, v in zip(AXES, c.tbg.alpha_c, strict=True) if v != 0.0}
    try:
        return with_values(profile, values)
    except EditRefused as err:
        hint = {"pid": "pid.kp=.. pid.ki=.. pid.kd=..", "asmc": "smc.alpha=.. smc.kd=..", "smcft": "smc.kd=.."}[ctype]
        raise EditRefused(f"{err.reason} — load a {label(ctype)} profile or set {hint}") from None


def with_differentiator(profile: Profile, dtype: str) -> Profile:
    """The profile with differentiator ``dtype`` ("levant" eq. 38, or "euler")."""
    values: dict[tuple[str, ...], Any] = {("differentiator", "type"): dtype}
    if dtype == "levant":
        values[("differentiator", "lowpass_tau_s")] = 0.0  # Levant takes no low-pass
    return with_values(profile, values)


_TOKEN = re.compile(r"[\s;]+")


def parse_assignments(text: str) -> dict[tuple[str, ...], Any]:
    """``"kd.z=150 ki.z=0.5 mission.duration_s=30"`` -> key paths and values.

    Paths are relative to ``controller`` unless they start with a profile section name;
    tokens are separated by spaces or ``;`` (a trailing comma is ignored).
    """
    out: dict[tuple[str, ...], Any] = {}
    tokens = [t.rstrip(",") for t in _TOKEN.split(text.strip()) if t.rstrip(",")]
    if not tokens:
        raise EditRefused("type key=value, e.g. smc.kd.z=150 (paths under controller unless a section is named)")
    for tok in tokens:
        key, sep, raw = tok.partition("=")
        if not sep or not key or not raw:
            raise EditRefused(f"{tok!r}: expected key=value, e.g. smc.kd.z=150")
        path = tuple(key.split("."))
        if any(not p for p in path):
            raise EditRefused(f"{key!r}: empty part in the key path")
        if path[0] not in _SECTIONS:
            path = ("controller",) + path
        out[path] = parse_value(raw)
    return out


def with_assignments(profile: Profile, text: str) -> Profile:
    """The profile with the ``key=value`` settings of :func:`parse_assignments`, validated."""
    return with_values(profile, parse_assignments(text))


#: the target field's keys: depth (m), heading (deg), tb (s)
_TARGET_KEYS = ("depth", "heading", "tb")


def parse_target(text: str) -> tuple[float | None, float | None, float | None]:
    """``"depth=0.8 heading=90 tb=5"`` -> (depth m, heading deg, t_b s), each None when not
    given; at least a depth or a heading (``Operator.set_target`` checks the rest)."""
    got: dict[str, float] = {}
    for tok in (t.rstrip(",") for t in _TOKEN.split(text.strip()) if t.rstrip(",")):
        key, sep, raw = tok.partition("=")
        if not sep or key not in _TARGET_KEYS:
            raise EditRefused(f"{tok!r}: expected depth=M, heading=DEG or tb=S, e.g. depth=0.8 heading=90 tb=5")
        try:
            got[key] = float(raw)
        except ValueError:
            raise EditRefused(f"{tok!r}: {raw!r} is not a number") from None
    if "depth" not in got and "heading" not in got:
        raise EditRefused("give depth=M and/or heading=DEG (tb=S optional), e.g. depth=0.8 tb=5")
    return got.get("depth"), got.get("heading"), got.get("tb")
