"""Plant overlays: a vehicle model identified from a dive (``gcs identify``) for the simulator to fly.

A plant overlay is a YAML file with the one top-level key ``sim`` and under it ``vehicle`` and/or ``thrusters``,
whose keys are those of :class:`sitl.params.VehicleParams` / :class:`~sitl.params.ThrusterParams` exactly as a
profile's ``sim.vehicle`` / ``sim.thrusters`` sections take them::

    sim:
      vehicle: {mass: 11.5, added_mass: [-5.5, -12.7, -18.2, -0.12, -0.12, -0.15]}
      thrusters: {thrust_scale: 1.0}

:func:`load_plant` checks that shape and turns it into flat dotted overrides (the form ``load_profile(...,
overrides=...)`` takes, so the plant travels to study workers as plain data inside the validated profile); the
parameters themselves are checked by the profile's own validation when the plant is applied
(:func:`load_with_plant`), an error in them named in the plant's file. Precedence: the profile, then the plant,
then ``--set``/``--tb``/``--vary`` (so ``--vary sim.vehicle.drag_scale=...`` scales the identified damping).
"""

from __future__ import annotations

import hashlib
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from gcs.errors import ProfileError
from gcs.profile.profile import Profile
from gcs.profile.types import KeyPath, show
from gcs.profile.yaml_io import _read_yaml, load_profile, parse_profile, profile_to_dict

__all__ = ["Plant", "load_plant", "load_with_plant", "check_line", "SECTIONS"]

#: the ``sim`` sections a plant overlay may set: the vehicle's model, not its world (seed, current, battery)
SECTIONS = ("vehicle", "thrusters")
_WHAT = "a plant overlay: a mapping with the one key sim"


@dataclass(frozen=True)
class Plant:
    """A plant overlay as read: its file (as given), the SHA-256 of its bytes (hex) and its parameters as flat
    dotted overrides (``{"sim.vehicle.mass": 11.5, ...}``), with each one's line in the file for errors."""

    path: str
    sha256: str
    overrides: dict[str, Any] = field(hash=False)
    lines: dict[str, int | None] = field(default_factory=dict, hash=False, compare=False, repr=False)

    @property
    def label(self) -> str:
        """``"plant.yaml (sha256 0123456789ab)"``: how reports and tuned profiles name the plant they flew."""
        return f"{self.path} (sha256 {self.sha256[:12]})"

    def record(self) -> dict[str, Any]:
        """The plant for a summary.json."""
        return {"path": self.path, "sha256": self.sha256, "parameters": len(self.overrides)}


def _mapping(value: Any, file: str, path: KeyPath, lines: Mapping[KeyPath, int | None], what: str) -> dict[Any, Any]:
    if not isinstance(value, dict):
        raise ProfileError(file, ".".join(map(str, path)), f"expected {what}, got {show(value)}", line=lines.get(path))
    return value


def load_plant(path: str | Path) -> Plant:
    """Read a plant overlay; its shape is checked here, its parameters when it is applied.

    Raises
    ------
    gcs.errors.ProfileError
        Unreadable file, malformed YAML, a top-level key other than ``sim``, a ``sim`` key other than
        ``vehicle``/``thrusters``, a section that is not a mapping, a parameter name that is not a plain
        string, or no parameter at all: one line naming the file and the key.
    """
    file = str(path)
    try:
        raw = Path(path).read_bytes()
    except OSError as err:
        raise ProfileError(file, None, f"cannot read the file: {err.strerror or err}") from None
    try:
        data, lines = _read_yaml(raw, file)
    except ProfileError as err:  # the reader words an empty or non-mapping top level for profiles
        if err.key_path is None and err.problem.startswith(("empty profile", "the top level must be")):
            got = err.problem.rpartition(", got ")[2] if ", got " in err.problem else "an empty file"
            raise ProfileError(file, None, f"expected {_WHAT}, got {got}", line=err.line) from None
        raise
    for key in data:
        if key != "sim":
            raise ProfileError(file, str(key), "unknown top-level key in a plant overlay (expected only sim)",
                               line=lines.get((key,)))
    if "sim" not in data:
        raise ProfileError(file, None, f"expected {_WHAT}, got an empty mapping", line=1)
    sim = _mapping(data["sim"], file, ("sim",), lines, "a mapping with vehicle and/or thrusters")
    overrides: dict[str, Any] = {}
    where: dict[str, int | None] = {}
    for section, params in sim.items():
        if section not in SECTIONS:
            raise ProfileError(file, f"sim.{section}", "unknown key in a plant overlay (expected vehicle or "
                               "thrusters: the vehicle's model, not its world)", line=lines.get(("sim", section)))
        params = _mapping(params, file, ("sim", section), lines, f"a mapping of simulator {section} parameters")
        for name, value in params.items():
            if not isinstance(name, str) or not name or "." in name:  # a dotted name would nest in the overrides
                raise ProfileError(file, f"sim.{section}", f"expected parameter names, got {show(name)}",
                                   line=lines.get(("sim", section, name)))
            overrides[f"sim.{section}.{name}"] = value
            where[f"sim.{section}.{name}"] = lines.get(("sim", section, name))
    if not overrides:  # an overlay that sets nothing is a mistake, not a plant
        raise ProfileError(file, "sim", "expected parameters under sim.vehicle and/or sim.thrusters, got none",
                           line=lines.get(("sim",)))
    return Plant(file, hashlib.sha256(raw).hexdigest(), overrides, where)


def _under(key_path: str, key: str) -> bool:
    return key_path == key or key_path.startswith((key + ".", key + "["))


def _leaves(overrides: Mapping[str, Any], prefix: str = "") -> list[str]:
    """The dotted keys an override mapping sets (a mapping value sets its keys, not the whole section)."""
    out = []
    for k, v in overrides.items():
        key = f"{prefix}{k}"
        out += _leaves(v, key + ".") if isinstance(v, Mapping) and v else [key]
    return out


def _blamed(err: ProfileError, plant: Plant, overrides: Mapping[str, Any]) -> ProfileError:
    """``err`` named in the plant's file (and line) when the value it is about came from the plant."""
    at = err.key_path
    hit = None if at is None else next((k for k in plant.overrides if _under(at, k)), None)
    if at is None or hit is None or any(_under(at, k) for k in _leaves(overrides)):
        return err
    return ProfileError(plant.path, at, err.problem, line=plant.lines.get(hit))


def load_with_plant(path: str | Path, plant: Plant | str | Path | None,
                    overrides: Mapping[str, Any] | None = None) -> Profile:
    """``load_profile(path, overrides)`` flying ``plant`` (a :class:`Plant` or its file; None: none): the plant's
    parameters set over the profile's and under ``overrides``.

    Raises
    ------
    gcs.errors.ProfileError
        As :func:`load_profile`; a bad plant parameter named in the plant's file, at its line.
    """
    if plant is None:
        return load_profile(path, overrides=dict(overrides or {}) or None)
    plant = plant if isinstance(plant, Plant) else load_plant(plant)
    try:
        return load_profile(path, overrides={**plant.overrides, **(overrides or {})})
    except ProfileError as err:
        raise _blamed(err, plant, overrides or {}) from None


def _is_plant(path: str) -> bool:
    """Whether ``path`` reads as a mapping whose only key is ``sim`` (else it is checked as a profile)."""
    try:
        data, _ = _read_yaml(Path(path).read_bytes(), path)
    except (OSError, ProfileError):
        return False
    return list(data) == ["sim"]


def check_line(path: str, load: Callable[[str], Profile], base: Callable[[], Profile]) -> str:
    """``gcs check``'s line for ``path``: a plant overlay applied onto ``base()`` (the TUI's default profile),
    anything else a profile read with ``load``.

    Raises
    ------
    gcs.errors.ProfileError
        What is wrong with the file (a plant parameter named in the plant's file).
    """
    if not _is_plant(path):
        p = load(path)
        return f"{path}: ok ({p.controller.type}, {p.loop.rate_hz:g} Hz, {p.mission.length_text})"
    plant = load_plant(path)
    profile = base()
    data = profile_to_dict(profile)
    for key, value in plant.overrides.items():
        _, section, name = key.split(".")
        data["sim"].setdefault(section, {})[name] = value
    try:
        parse_profile(data, profile.source)
    except ProfileError as err:
        raise _blamed(err, plant, {}) from None
    return f"{path}: ok (plant overlay: {len(plant.overrides)} parameters)"
