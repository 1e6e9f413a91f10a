"""Profiles from and to YAML: reading (line numbers, duplicate keys, size limits), overrides,
validation with one-line errors, and the "profile as run" written back.

This module does no I/O except :func:`load_profile` reading the one file, and reads no clock.
"""

from __future__ import annotations

import math
import re
from collections.abc import Iterable, Mapping
from pathlib import Path
from typing import Any

import yaml
from pydantic import TypeAdapter, ValidationError
from pydantic_core import ErrorDetails

from gcs.errors import ProfileError, one_line
from gcs.profile.document import Profile
from gcs.profile.fields import show, thaw
from gcs.profile.models import CONTROLLER_TYPES
from gcs.profile.trajectory import _UNIT_KEYS as UNIT_KEYS
from gcs.profile.trajectory import ANGLE_AXES, PLANE_TYPES, TRAJECTORY_TYPES, to_degrees
from sitl.params import error_location

KeyPath = tuple[str | int, ...]
_ADAPTER = TypeAdapter(Profile)


class _Invalid(Exception):
    """Internal: a validation failure at a key path, before the file name is attached."""

    def __init__(self, path: KeyPath, problem: str) -> None:
        super().__init__(problem)
        self.path, self.problem = path, problem


def _format_path(path: Iterable[str | int]) -> str:
    out = ""
    for part in path:
        out += f"[{part}]" if isinstance(part, int) else ("." if out else "") + str(part)
    return out


def _yaml_path(err: ErrorDetails) -> KeyPath:
    """pydantic's error location as the YAML key path: without the union tags, with the
    ``_deg`` names the user wrote."""
    path: list[str | int] = []
    tag = None
    loc = tuple(err["loc"])
    for n, part in enumerate(error_location(err)):
        if len(path) == 2 and path[0] == "trajectory" and part in TRAJECTORY_TYPES + PLANE_TYPES:
            tag = part  # the discriminated union's tag: an error inside a reference
            continue
        if n < len(loc) and isinstance(part, str):  # a field's name, not the key as written
            if part.endswith("_rad"):
                part = part[:-4] + "_deg"
            elif len(path) == 2 and path[1] in ANGLE_AXES and tag is not None and part in UNIT_KEYS.get(tag, ()):
                part = f"{part}_deg"
        path.append(part)
    return tuple(path)


def _problem(err: ErrorDetails) -> str:
    kind, c = err["type"], err.get("ctx", {})
    if kind == "profile" or (kind == "expected" and c.get("at")):
        return err["msg"]
    if kind == "expected":
        return f"expected {c['what']}, got {show(err['input'])}"
    if kind == "missing":
        last = err["loc"][-1] if err["loc"] else ""
        return "required key is missing" + (f" (one of {', '.join(CONTROLLER_TYPES)})" if last == "type" else "")
    if kind in ("unexpected_keyword_argument", "extra_forbidden"):
        return "unknown key"
    msg = err["msg"]
    return f"{msg[:1].lower()}{msg[1:]}, got {show(err['input'])}"


def _validate(data: Any, source: str) -> Profile:
    if not isinstance(data, Mapping):
        raise _Invalid((), f"the top level must be a mapping of profile keys, got {show(data)}")
    try:
        profile = _ADAPTER.validate_python(data, context={"yaml": True, "source": source})
    except ValidationError as exc:
        err = exc.errors()[0]
        raise _Invalid(_yaml_path(err), _problem(err)) from None
    object.__setattr__(profile, "source", source)  # not part of equality: no re-validation
    base = {k: v for k, v in data.items() if k != "fleet"}
    for i, member in enumerate(profile.fleet or ()):
        try:
            _validate(_deep_merge(base, member.to_dict()), source)
        except _Invalid as err:
            raise _Invalid(("fleet", i, *err.path), err.problem) from None
    return profile


def _deep_merge(base: Mapping[str, Any], over: Mapping[str, Any]) -> dict[str, Any]:
    """``base`` with ``over`` merged key by key (mappings recursively; anything else replaces)."""
    out = dict(base)
    for k, v in over.items():
        old = out.get(k)
        out[k] = _deep_merge(old, v) if isinstance(v, Mapping) and isinstance(old, Mapping) else v
    return out


def parse_profile(data: Mapping[str, Any], source: str = "<profile>") -> Profile:
    """Validate profile data (as loaded from YAML: mappings, lists, numbers, strings,
    booleans, None) into a :class:`Profile`; ``source`` names it in errors and gives the
    default ``name`` (its stem).

    Raises
    ------
    ProfileError
        On any unknown key, bad value or contradiction; one-line message
        ``"<source>: <key.path>: <what was expected>, got <value>"``.
    """
    try:
        return _validate(data, source)
    except _Invalid as err:
        raise ProfileError(source, _format_path(err.path) or None, err.problem) from None


_MAX_FILE_BYTES = 1_000_000
_MAX_NODES = 100_000


class _Loader(yaml.SafeLoader):
    """SafeLoader that also reads YAML 1.2 floats such as ``1e-3`` (PyYAML reads a string)."""


_Loader.add_implicit_resolver(
    "tag:yaml.org,2002:float",
    re.compile(r"^[-+]?(?:[0-9][0-9_]*(?:\.[0-9_]*)?|\.[0-9_]+)[eE][-+]?[0-9]+$"),
    list("-+0123456789."),
)

_MERGE_TAG = "tag:yaml.org,2002:merge"


class _YAMLProblem(Exception):
    def __init__(self, problem: str, line: int | None, path: tuple | None = None) -> None:
        super().__init__(problem)
        self.problem, self.line, self.path = problem, line, path


def _line(node_or_mark: Any) -> int | None:
    mark = getattr(node_or_mark, "start_mark", node_or_mark)
    return None if mark is None else mark.line + 1


class _Builder:
    """Builds plain data from a composed YAML node tree, recording each key's line."""

    def __init__(self) -> None:
        self.lines: dict[tuple, int] = {}
        self.constructor = _Loader("")
        self.count = 0
        self.stack: set[int] = set()

    def build(self, node: yaml.Node, path: tuple) -> Any:
        self.count += 1
        if self.count > _MAX_NODES:
            raise _YAMLProblem(f"too many YAML nodes (more than {_MAX_NODES}; alias bomb?)", _line(node))
        if id(node) in self.stack:
            raise _YAMLProblem("recursive YAML alias", _line(node), path)
        if isinstance(node, yaml.ScalarNode):
            try:
                return self.constructor.construct_object(node, deep=True)
            except yaml.YAMLError as err:
                raise _YAMLProblem(_yaml_problem_text(err), _line(node), path) from None
        if node.tag not in ("tag:yaml.org,2002:map", "tag:yaml.org,2002:seq"):
            raise _YAMLProblem(f"invalid YAML: unsupported tag {node.tag}", _line(node), path)
        self.stack.add(id(node))
        try:
            if isinstance(node, yaml.SequenceNode):
                return [self.build(item, path + (i,)) for i, item in enumerate(node.value)]
            return self._mapping(node, path)
        finally:
            self.stack.discard(id(node))

    def _mapping(self, node: yaml.MappingNode, path: tuple) -> dict:
        out: dict = {}
        first_line: dict = {}
        merged: dict = {}
        for key_node, value_node in node.value:
            if key_node.tag == _MERGE_TAG:
                sources = value_node.value if isinstance(value_node, yaml.SequenceNode) else [value_node]
                for src in sources:
                    value = self.build(src, path)
                    if not isinstance(value, dict):
                        raise _YAMLProblem("a merge key (<<) needs a mapping", _line(src), path)
                    for k, v in value.items():
                        merged.setdefault(k, v)
                continue
            if not isinstance(key_node, yaml.ScalarNode):
                raise _YAMLProblem("mapping keys must be plain strings", _line(key_node), path or None)
            key = self.build(key_node, path)
            if isinstance(key, (list, dict)):
                raise _YAMLProblem("mapping keys must be plain strings", _line(key_node), path or None)
            line = _line(key_node)
            if key in out:
                raise _YAMLProblem(
                    f"duplicate key (first at line {first_line[key]})",
                    line,
                    path + (key,),
                )
            first_line[key] = line
            if line is not None:
                self.lines[path + (key,)] = line
            out[key] = self.build(value_node, path + (key,))
        for k, v in merged.items():
            out.setdefault(k, v)  # explicit keys win over merged ones, as in YAML's merge
        return out


def _yaml_problem_text(err: yaml.YAMLError) -> str:
    problem = getattr(err, "problem", None) or str(err)
    context = getattr(err, "context", None)
    text = f"{context}, {problem}" if context else problem
    return f"invalid YAML: {one_line(text)}"


def _read_yaml(raw: bytes, file: str) -> tuple[Any, dict[tuple, int]]:
    """Bytes -> (plain data, {key path: line}); raises ProfileError on malformed input."""
    if len(raw) > _MAX_FILE_BYTES:
        raise ProfileError(file, None, f"file is too large for a profile ({len(raw)} bytes)", line=1)
    nul = raw.find(b"\x00")
    if nul >= 0:
        line = raw.count(b"\n", 0, nul) + 1
        raise ProfileError(file, None, "binary file, not YAML text (NUL byte)", line=line)
    try:
        text = raw.decode("utf-8-sig")
    except UnicodeDecodeError as err:
        line = raw.count(b"\n", 0, err.start) + 1
        raise ProfileError(file, None, f"not UTF-8 text (invalid byte 0x{raw[err.start]:02x}); binary file?", line=line) from None
    try:
        node = yaml.compose(text, Loader=_Loader)
    except yaml.MarkedYAMLError as err:
        mark = err.problem_mark or err.context_mark
        raise ProfileError(file, None, _yaml_problem_text(err), line=_line(mark)) from None
    except yaml.YAMLError as err:
        raise ProfileError(file, None, _yaml_problem_text(err), line=1) from None
    if node is None:
        raise ProfileError(file, None, "empty profile (expected a mapping of profile keys)", line=1)
    if not isinstance(node, yaml.MappingNode):
        kind = "a list" if isinstance(node, yaml.SequenceNode) else "a single value"
        raise ProfileError(
            file, None, f"the top level must be a mapping of profile keys, got {kind}", line=_line(node)
        )
    builder = _Builder()
    try:
        data = builder.build(node, ())
    except _YAMLProblem as err:
        raise ProfileError(file, _format_path(err.path or ()) or None, err.problem, line=err.line) from None
    return data, builder.lines


def _split_override_key(key: Any) -> tuple[str, ...]:
    if not isinstance(key, str) or not key or any(not part for part in key.split(".")):
        raise ValueError(f"override keys must be dotted key paths like 'controller.t_b_s', got {key!r}")
    return tuple(key.split("."))


def _apply_overrides(data: dict, overrides: Mapping, file: str) -> set[tuple]:
    """Merge overrides into ``data`` in place; returns the key paths they set."""
    touched: set[tuple] = set()

    def put(target: dict, path: tuple, value: Any) -> None:
        node = target
        for i, part in enumerate(path[:-1]):
            child = node.get(part)
            if child is None:
                child = node[part] = {}
            if not isinstance(child, dict):
                raise ProfileError(
                    file,
                    _format_path(path[: i + 1]),
                    f"cannot apply override {_format_path(path)}: "
                    f"{_format_path(path[: i + 1])} is {show(child)}, not a mapping",
                    note="from overrides",
                )
            node = child
        if isinstance(value, Mapping):
            existing = node.get(path[-1])
            if not isinstance(existing, dict):
                existing = node[path[-1]] = {}
            for k, v in value.items():
                put(target, path + _split_override_key(k), v)
            touched.add(path)
        else:
            node[path[-1]] = list(value) if isinstance(value, tuple) else value
            touched.add(path)

    for key, value in overrides.items():
        try:
            path = _split_override_key(key)
        except ValueError as err:
            raise ProfileError(file, None, str(err), note="from overrides") from None
        put(data, path, value)
    return touched


def load_profile(path: str | Path, overrides: Mapping[str, Any] | None = None) -> Profile:
    """Read, validate and freeze a YAML mission profile.

    ``overrides`` are set before validation, as nested mappings and/or dotted key paths
    (``{"controller.t_b_s": 3.0, "loop": {"rate_hz": 50}}``), in YAML's kinds (degrees on
    ``_deg`` keys); a mapping is merged key by key, anything else replaces. Errors caused by
    an override say "(from overrides)" instead of a line number.

    Raises
    ------
    ProfileError
        Unreadable file, malformed YAML (with the line), unknown key, bad value or
        contradiction; one line: ``"<file>: <key.path>: <problem> (line N)"``.
    """
    file = str(path)
    try:
        raw = Path(path).read_bytes()
    except OSError as err:
        raise ProfileError(file, None, f"cannot read the file: {err.strerror or err}") from None
    data, lines = _read_yaml(raw, file)
    touched = _apply_overrides(data, overrides, file) if overrides else set()
    try:
        return _validate(data, file)
    except _Invalid as err:
        overridden = any(err.path[: len(t)] == t or t[: len(err.path)] == err.path for t in touched if err.path)
        line = None
        if not overridden:
            p = err.path
            while p and p not in lines:
                p = p[:-1]
            line = lines.get(p)
        raise ProfileError(file, _format_path(err.path) or None, err.problem, line=line,
                           note="from overrides" if overridden else None) from None


def parse_overrides(items: Iterable[str]) -> dict:
    """``["controller.t_b_s=3", "loop.rate_hz=50"]`` -> ``{"controller.t_b_s": 3, ...}``.

    Each value is read as a YAML scalar or flow collection (``3`` is an int, ``sat`` a
    string, ``{z: 1}`` a mapping, ``null`` None).

    Raises
    ------
    ValueError
        For an item without ``=`` or with an unreadable value.
    """
    out: dict = {}
    for item in items:
        key, sep, text = str(item).partition("=")
        key = key.strip()
        if not sep or not key:
            raise ValueError(f"expected KEY=VALUE (e.g. controller.t_b_s=3), got {item!r}")
        _split_override_key(key)
        try:
            value = yaml.load(text, Loader=_Loader) if text.strip() else None
        except yaml.YAMLError as err:
            raise ValueError(f"{key}: cannot read value {text!r}: {_yaml_problem_text(err)}") from None
        out[key] = value
    return out


def shortest_degrees(rad: float) -> float:
    """Degrees that convert back to exactly ``rad`` when possible (exact round trips)."""
    d = math.degrees(rad)
    if not math.isfinite(d):
        return d
    # Prefer the shortest decimal that maps back exactly (30.0 rather than 29.999999999999996).
    for digits in range(16):
        r = round(d, digits)
        if math.radians(r) == rad:
            return r
    candidates = [d]
    lo = hi = d
    for _ in range(8):
        lo, hi = math.nextafter(lo, -math.inf), math.nextafter(hi, math.inf)
        candidates += [lo, hi]
    for c in candidates:
        if math.radians(c) == rad:
            return c
    return d


def _degrees_back(value: Any) -> Any:
    """Dumped data with every ``*_rad`` key back as ``*_deg`` in degrees."""
    if isinstance(value, dict):
        return {(k[:-4] + "_deg" if k.endswith("_rad") else k): (shortest_degrees(v) if k.endswith("_rad")
                                                                 else _degrees_back(v)) for k, v in value.items()}
    return value


def profile_to_dict(p: Profile) -> dict[str, Any]:
    """Plain data for a profile, every value explicit; ``parse_profile`` of it equals ``p``.

    Used to save the "profile as run" next to a run's logs: dumped by pydantic, angles back
    in degrees on ``_deg`` keys, per-axis values as one number when all six are equal and as
    a mapping of the non-zero axes otherwise; None (absent) members left out.
    """
    d: dict[str, Any] = _degrees_back(_ADAPTER.dump_python(p, exclude_none=True))
    del d["source"]
    traj = d["trajectory"]
    for axis, ref in traj.items():
        ref = {"type": ref.pop("type"), **ref}  # the tag first, as people write it
        traj[axis] = to_degrees(ref) if axis in ANGLE_AXES else ref
    return thaw(d)  # type: ignore[no-any-return]  # a dict stays a dict


def fleet_members(p: Profile) -> list[Profile]:
    """The profiles of a fleet section's vehicles (just ``[p]`` when it has none)."""
    if not p.fleet:
        return [p]
    base = {k: v for k, v in profile_to_dict(p).items() if k != "fleet"}
    return [parse_profile(_deep_merge(base, m.to_dict()), p.source) for m in p.fleet]


def dump_profile(p: Profile) -> str:
    """YAML text of :func:`profile_to_dict` (key order kept), for saving a profile as run."""
    return yaml.safe_dump(profile_to_dict(p), sort_keys=False, default_flow_style=None, allow_unicode=True)
