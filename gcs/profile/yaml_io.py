"""Profiles from and to YAML: reading (lines, limits), overrides, validation with one-line errors, and the "profile
as run" written back. No I/O but :func:`load_profile` reading the file."""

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
from gcs.profile.control import CONTROLLER_TYPES
from gcs.profile.profile import Profile
from gcs.profile.trajectory import PLANE_TYPES, TRAJECTORY_TYPES, yaml_key
from gcs.profile.types import ANGLE_AXES, ERROR_KIND, KeyPath, not_one_of, show, thaw
from sitl.param_types import ERROR_KIND as SIM_ERROR_KIND
from sitl.param_types import error_location

_ADAPTER = TypeAdapter(Profile)
_MAX_FILE_BYTES, _MAX_NODES = 1_000_000, 100_000
_MERGE_TAG = "tag:yaml.org,2002:merge"


class _Invalid(Exception):
    """A problem at a key path, before the file name (and line) is attached."""
    def __init__(self, path: KeyPath, problem: str, line: int | None = None) -> None:
        super().__init__(problem)
        self.path, self.problem, self.line = path, problem, line


def _format_path(path: Iterable[str | int]) -> str:
    return "".join(f"[{part}]" if isinstance(part, int) else f".{part}" for part in path).removeprefix(".")


def _yaml_path(err: ErrorDetails) -> KeyPath:
    """pydantic's error location as the YAML key path: no union tag, ``_deg`` names as written."""
    path: list[str | int] = []
    tag, loc = None, tuple(err["loc"])
    for n, part in enumerate(error_location(err)):
        if len(path) == 2 and path[0] == "trajectory" and part in TRAJECTORY_TYPES + PLANE_TYPES:
            tag = part
            continue
        if n < len(loc) and isinstance(part, str):  # a field's name, not a key as written
            part = yaml_key(part, tag, len(path) == 2 and path[1] in ANGLE_AXES)
        path.append(part)
    return (*path, "type") if err["type"].startswith("union_tag") else tuple(path)


def _problem(err: ErrorDetails) -> str:
    """The problem's words: the profile's checks and the simulator's word their own; pydantic's are worded here."""
    kind, c = err["type"], err.get("ctx", {})
    if kind in (ERROR_KIND, SIM_ERROR_KIND):
        return err["msg"]
    if kind == "literal_error":  # a Literal's choices, from pydantic's "'a', 'b' or 'c'"
        return not_one_of(err["input"], re.findall(r"'([^']*)'", c["expected"]))
    if kind.startswith("union_tag"):  # a reference's type
        types = PLANE_TYPES if err["loc"][-1] == "plane" else TRAJECTORY_TYPES
        if kind == "union_tag_invalid":
            return not_one_of(err["input"]["type"], types)
        return f"required key is missing (one of {', '.join(types)})"
    if kind == "missing":
        last = err["loc"][-1] if err["loc"] else ""
        return "required key is missing" + (f" (one of {', '.join(CONTROLLER_TYPES)})" if last == "type" else "")
    return f"{err['msg'][:1].lower()}{err['msg'][1:]}, got {show(err['input'])}"


def _validate(data: Any, source: str) -> Profile:
    if not isinstance(data, Mapping):
        raise _Invalid((), f"the top level must be a mapping of profile keys, got {show(data)}")
    try:
        profile = _ADAPTER.validate_python(data, context={"yaml": True, "source": source})
    except ValidationError as exc:
        err = exc.errors()[0]
        raise _Invalid(_yaml_path(err), _problem(err)) from None
    object.__setattr__(profile, "source", source)  # not part of equality: no need to re-validate
    base = {k: v for k, v in data.items() if k != "fleet"}
    for i, member in enumerate(profile.fleet or ()):  # each member must make a valid profile
        try:
            _validate(_deep_merge(base, thaw(member)), source)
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
    """Validate data as YAML gives it; ``source`` names it in errors (its stem: the default ``name``)."""
    try:
        return _validate(data, source)
    except _Invalid as err:
        raise ProfileError(source, _format_path(err.path) or None, err.problem) from None


def _line(node_or_mark: Any) -> int | None:
    return None if (mark := getattr(node_or_mark, "start_mark", node_or_mark)) is None else mark.line + 1


def _yaml_problem_text(err: yaml.YAMLError) -> str:
    problem, context = getattr(err, "problem", None) or str(err), getattr(err, "context", None)
    return f"invalid YAML: {one_line(f'{context}, {problem}' if context else problem)}"


class _Loader(yaml.SafeLoader):
    """SafeLoader that also reads YAML 1.2 floats such as ``1e-3`` (PyYAML reads a string), records each key's line
    under its key path, and refuses duplicate keys, keys that are not scalars, tags on collections, recursive
    aliases and more than ``_MAX_NODES`` nodes with aliases expanded (an alias bomb)."""

    def __init__(self, stream: str) -> None:
        super().__init__(stream)
        self.lines: dict[KeyPath, int | None] = {}
        self.path: KeyPath = ()
        self.count = 0

    def construct_object(self, node: yaml.Node, deep: bool = False) -> Any:
        self.count += 1
        if self.count > _MAX_NODES:
            raise _Invalid((), f"too many YAML nodes (more than {_MAX_NODES}; alias bomb?)", _line(node))
        if node in self.recursive_objects:
            raise _Invalid(self.path, "recursive YAML alias", _line(node))
        if not isinstance(node, yaml.ScalarNode) and node.tag not in ("tag:yaml.org,2002:map", "tag:yaml.org,2002:seq"):
            raise _Invalid(self.path, f"invalid YAML: unsupported tag {node.tag}", _line(node))
        self.constructed_objects.pop(node, None)  # an alias is built (and counted) again: no shared values
        return super().construct_object(node, deep=True)

    def construct_sequence(self, node: yaml.SequenceNode, deep: bool = False) -> list[Any]:
        path, out = self.path, []
        for i, item in enumerate(node.value):  # an item's keys have their lines under its index
            self.path = (*path, i)
            out.append(self.construct_object(item))
        self.path = path
        return out

    def construct_mapping(self, node: yaml.MappingNode, deep: bool = False) -> dict[Any, Any]:
        path, out, merged = self.path, dict[Any, Any](), dict[Any, Any]()
        for key_node, value_node in node.value:
            if key_node.tag == _MERGE_TAG:  # explicit keys win over merged ones, the first merged over the next
                for src in value_node.value if isinstance(value_node, yaml.SequenceNode) else [value_node]:
                    if not isinstance(value := self.construct_object(src), dict):
                        raise _Invalid(path, "a merge key (<<) needs a mapping", _line(src))
                    merged = {**value, **merged}
                continue
            key = self.construct_object(key_node) if isinstance(key_node, yaml.ScalarNode) else None
            if key is None or isinstance(key, (list, dict)):
                raise _Invalid(path, "mapping keys must be plain strings", _line(key_node))
            if key in out:
                first = self.lines.get((*path, key))
                raise _Invalid((*path, key), f"duplicate key (first at line {first})", _line(key_node))
            self.lines[(*path, key)], self.path = _line(key_node), (*path, key)
            out[key] = self.construct_object(value_node)
            self.path = path
        return {**merged, **out}


_Loader.add_implicit_resolver("tag:yaml.org,2002:float",
                              re.compile(r"^[-+]?(?:[0-9][0-9_]*(?:\.[0-9_]*)?|\.[0-9_]+)[eE][-+]?[0-9]+$"),
                              list("-+0123456789."))


def _read_yaml(raw: bytes, file: str) -> tuple[Any, dict[KeyPath, int | None]]:
    """Bytes -> (plain data, {key path: line}); raises ProfileError on malformed input."""
    if len(raw) > _MAX_FILE_BYTES:
        raise ProfileError(file, None, f"file is too large for a profile ({len(raw)} bytes)", line=1)
    if (nul := raw.find(b"\x00")) >= 0:
        raise ProfileError(file, None, "binary file, not YAML text (NUL byte)", line=raw.count(b"\n", 0, nul) + 1)
    try:
        text = raw.decode("utf-8-sig")
    except UnicodeDecodeError as err:
        raise ProfileError(file, None, f"not UTF-8 text (invalid byte 0x{raw[err.start]:02x}); binary file?",
                           line=raw.count(b"\n", 0, err.start) + 1) from None
    loader = None
    try:
        loader = _Loader(text)
        node = loader.get_single_node()
        if node is None:
            raise ProfileError(file, None, "empty profile (expected a mapping of profile keys)", line=1)
        if not isinstance(node, yaml.MappingNode):
            kind = "a list" if isinstance(node, yaml.SequenceNode) else "a single value"
            raise ProfileError(file, None, f"the top level must be a mapping of profile keys, got {kind}",
                               line=_line(node))
        return loader.construct_document(node), loader.lines
    except yaml.YAMLError as err:
        mark = getattr(err, "problem_mark", None) or getattr(err, "context_mark", None)
        raise ProfileError(file, _format_path(loader.path if loader else ()) or None, _yaml_problem_text(err),
                           line=_line(mark) or 1) from None
    except _Invalid as err:
        raise ProfileError(file, _format_path(err.path) or None, err.problem, line=err.line) from None


def _split_override_key(key: Any) -> tuple[str, ...]:
    if not isinstance(key, str) or not key or any(not part for part in key.split(".")):
        raise ValueError(f"override keys must be dotted key paths like 'controller.t_b_s', got {key!r}")
    return tuple(key.split("."))


def _apply_overrides(data: dict[str, Any], overrides: Mapping[str, Any], file: str) -> set[KeyPath]:
    """Merge overrides into ``data`` in place; returns the key paths they set."""
    touched: set[KeyPath] = set()

    def put(prefix: tuple[str, ...], key: Any, value: Any) -> None:
        try:
            path = prefix + _split_override_key(key)
        except ValueError as err:
            raise ProfileError(file, None, str(err), note="from overrides") from None
        node = data
        for i, part in enumerate(path[:-1]):
            child = node.get(part)
            if child is None:
                child = node[part] = {}
            if not isinstance(child, dict):
                where = _format_path(path[: i + 1])
                raise ProfileError(file, where, f"cannot apply override {_format_path(path)}: {where} is "
                                   f"{show(child)}, not a mapping", note="from overrides")
            node = child
        if isinstance(value, Mapping):
            if not isinstance(node.get(path[-1]), dict):
                node[path[-1]] = {}
            for k, v in value.items():
                put(path, k, v)
        else:
            node[path[-1]] = list(value) if isinstance(value, tuple) else value
        touched.add(path)

    for key, value in overrides.items():
        put((), key, value)
    return touched


def parse_overrides(items: Iterable[str]) -> dict[str, Any]:
    """``["controller.t_b_s=3", "smc.kd={z: 1}"]`` -> ``{"controller.t_b_s": 3, ...}``, values read as YAML;
    ``ValueError`` for an item without ``=`` or with an unreadable value."""
    out: dict[str, Any] = {}
    for item in items:
        key, sep, text = str(item).partition("=")
        key = key.strip()
        if not sep or not key:
            raise ValueError(f"expected KEY=VALUE (e.g. controller.t_b_s=3), got {item!r}")
        _split_override_key(key)
        try:
            out[key] = yaml.load(text, Loader=_Loader) if text.strip() else None
        except (yaml.YAMLError, _Invalid) as err:
            problem = err.problem if isinstance(err, _Invalid) else _yaml_problem_text(err)
            raise ValueError(f"{key}: cannot read value {text!r}: {problem}") from None
    return out


def load_profile(path: str | Path, overrides: Mapping[str, Any] | None = None) -> Profile:
    """Read and validate a YAML mission profile, ``overrides`` (nested or dotted keys) set first: a mapping merges
    key by key, anything else replaces; their errors say "(from overrides)" instead of the line."""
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
        line = next((lines[p] for n in range(len(err.path), 0, -1) if (p := err.path[:n]) in lines), None)
        raise ProfileError(file, _format_path(err.path) or None, err.problem, line=None if overridden else line,
                           note="from overrides" if overridden else None) from None


def shortest_degrees(rad: float) -> float:
    """Degrees that convert back to exactly ``rad``, shortest first (30.0, not 29.999999999999996)."""
    d = math.degrees(rad)
    near = [round(d, n) for n in range(16)] + [d + k * math.ulp(d) for k in sorted(range(-8, 9), key=abs)]
    return next((c for c in near if math.radians(c) == rad), d)


def _as_written(value: Any, angle: bool = False) -> Any:
    """Dumped data as YAML has it: the ``type`` tag first, :func:`yaml_key` names in degrees."""
    if not isinstance(value, dict):
        return value
    out: dict[str, Any] = {"type": value["type"]} if "type" in value else {}
    for k, v in value.items():
        name = yaml_key(k, value.get("type"), angle)
        if name == k:
            out[k] = _as_written(v, k in ANGLE_AXES)
        else:
            out[name] = [[t, shortest_degrees(x)] for t, x in v] if k == "points" else shortest_degrees(v)
    return out


def profile_to_dict(p: Profile) -> dict[str, Any]:
    """The "profile as run", every value explicit (None left out); ``parse_profile`` of it equals ``p``."""
    d: dict[str, Any] = thaw(_as_written(_ADAPTER.dump_python(p, exclude_none=True)))
    del d["source"]
    return d


def fleet_members(p: Profile) -> list[Profile]:
    """The profiles of a fleet section's vehicles (just ``[p]`` when it has none)."""
    base = {k: v for k, v in profile_to_dict(p).items() if k != "fleet"}
    return [parse_profile(_deep_merge(base, thaw(m)), p.source) for m in p.fleet] if p.fleet else [p]


def dump_profile(p: Profile) -> str:
    """YAML text of :func:`profile_to_dict` (key order kept), for saving a profile as run."""
    return yaml.safe_dump(profile_to_dict(p), sort_keys=False, default_flow_style=None, allow_unicode=True)
