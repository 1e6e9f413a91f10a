"""What ``gcs tune`` searches and how it scores a run (pure: no Optuna, no I/O).

Search space, per controller type: log-uniform ranges around the start profile's gains,
on the two axes the objective measures (depth ``z`` and heading ``yaw``; roll keeps its
start gains: it is regulated to 0 and not scored). A gain whose start value is 0 is not
searched (it stays 0; there is no "around" for a log range).

=======  ====================================================  ==========================
type     gains searched (each on z and yaw)                    range
=======  ====================================================  ==========================
pid      ``pid.kp``, ``pid.kd``                                start / 30 .. start x 30
         ``pid.ki``                                            start / 100 .. start x 100
asmc     ``smc.alpha``, ``smc.kd``                             start / 30 .. start x 30
         ``smc.ki``                                            start / 100 .. start x 100
smcft    ``smc.kd``, ``tbg.alpha_c``                           start / 30 .. start x 30
         ``smc.ki``                                            start / 100 .. start x 100
=======  ====================================================  ==========================

(integral gains get the wider range: the paper's are the least consistent between its
controllers, e.g. K_i = 0.001 on heading against a PID k_i of 1.)

Objective of one run (lower is better; dimensionless)::

    J = depth_rmse_m / depth_norm_m + yaw_rmse_deg / yaw_norm_deg + u_weight * u_rms

with the RMSEs after t_b (SMC-FT) or from the first crossing (PID, asymptotic SMC), as the
app computes them, normalised by the 2 cm / 2 deg "on the trajectory" bands by default
(an error at the band's size costs 1), and u_rms eq. (40) (0..1) weighted 0.5. A run that
trips a safety check, ends early, fails, has no RMSE window, or limit-cycles
(:mod:`gcs.study.limitcycle`) scores worst: :data:`WORST` plus its J (so among bad runs the
sampler still sees the less bad). A trial's value is the mean of its runs'
(seeds x ``--vary`` plant variants): one worst variant makes the trial far worse than any
trial that flies every variant.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

from gcs.errors import UsageError

if TYPE_CHECKING:
    from gcs.profile import Profile

__all__ = ["Gain", "Objective", "WORST", "search_space", "gain_overrides", "parse_objective", "run_score",
           "trial_value", "is_worst", "SPACE"]

#: The score of a run that trips safety, fails, ends early or limit-cycles.
WORST = 100.0
_AXES = ("x", "y", "z", "roll", "pitch", "yaw")
_TUNED_AXES = ("z", "yaw")

#: controller type -> (section.gain, range factor): the range is start / f .. start x f.
SPACE: dict[str, tuple[tuple[str, float], ...]] = {
    "pid": (("pid.kp", 30.0), ("pid.ki", 100.0), ("pid.kd", 30.0)),
    "asmc": (("smc.alpha", 30.0), ("smc.ki", 100.0), ("smc.kd", 30.0)),
    "smcft": (("smc.ki", 100.0), ("smc.kd", 30.0), ("tbg.alpha_c", 30.0)),
}


@dataclass(frozen=True)
class Gain:
    """One searched gain: ``name`` (``"smc.kd.z"``), its start value and log-uniform range."""

    name: str
    start: float
    low: float
    high: float

    @property
    def section(self) -> str:
        return self.name.rsplit(".", 1)[0]

    @property
    def axis(self) -> str:
        return self.name.rsplit(".", 1)[1]


def _vector(profile: Profile, section: str) -> tuple[float, ...]:
    node: Any = profile.controller
    for part in section.split("."):
        node = getattr(node, part)
    return tuple(float(v) for v in node)


def search_space(profile: Profile) -> list[Gain]:
    """The gains searched for ``profile``'s controller (see the module docstring).

    Raises
    ------
    gcs.errors.UsageError
        A controller type with no declared space, or nothing to search.
    """
    ctype = profile.controller.type
    if ctype not in SPACE:
        raise UsageError(f"gcs tune: no search space for controller type {ctype!r} (one of {', '.join(SPACE)})")
    out = []
    for section, f in SPACE[ctype]:
        vec = _vector(profile, section)
        for axis in _TUNED_AXES:
            if axis not in profile.controller.axes:
                continue
            v = vec[_AXES.index(axis)]
            if v > 0 and math.isfinite(v):
                out.append(Gain(f"{section}.{axis}", v, v / f, v * f))
    if not out:
        raise UsageError(f"gcs tune: {profile.source}: no non-zero gain on z or yaw to search")
    return out


def gain_overrides(profile: Profile, values: Mapping[str, float]) -> dict[str, dict[str, float]]:
    """Overrides (``controller.smc.kd: {z: .., roll: .., yaw: ..}``) that set the searched
    ``values`` (by :attr:`Gain.name`) and keep every other driven axis at ``profile``'s value:
    whole per-axis mappings, so a gain written as one number in the YAML is replaced cleanly."""
    out: dict[str, dict[str, float]] = {}
    for name, v in values.items():
        section, axis = name.rsplit(".", 1)
        key = f"controller.{section}"
        if key not in out:
            vec = _vector(profile, section)
            out[key] = {a: vec[_AXES.index(a)] for a in profile.controller.axes}
        out[key][axis] = float(v)
    return out


@dataclass(frozen=True)
class Objective:
    """The weights of :func:`run_score` (see the module docstring): m, deg, dimensionless."""

    depth_norm_m: float = 0.02
    yaw_norm_deg: float = 2.0
    u_weight: float = 0.5

    @property
    def text(self) -> str:
        return (f"depth_rmse_m / {self.depth_norm_m:g} + yaw_rmse_deg / {self.yaw_norm_deg:g} + "
                f"{self.u_weight:g} * u_rms; a run that trips safety, ends early, fails or limit-cycles "
                f"scores {WORST:g} + that; mean over the runs")


def parse_objective(text: str | None) -> Objective:
    """``"u_weight=0.2,depth_norm_m=0.01"`` -> :class:`Objective` (None: the defaults).

    Raises
    ------
    gcs.errors.UsageError
        An unknown name, a non-number, or a norm <= 0 / a weight < 0.
    """
    if not text:
        return Objective()
    names = ("depth_norm_m", "yaw_norm_deg", "u_weight")
    vals: dict[str, float] = {}
    for item in text.split(","):
        k, sep, v = item.partition("=")
        k = k.strip()
        if not sep or k not in names:
            raise UsageError(f"--objective: expected NAME=NUMBER with NAME one of {', '.join(names)}, got {item!r}")
        try:
            x = float(v)
        except ValueError:
            raise UsageError(f"--objective {k}: {v.strip()!r} is not a number") from None
        if not math.isfinite(x) or x < 0 or (x == 0 and k != "u_weight"):
            raise UsageError(f"--objective {k}: expected a {'number >= 0' if k == 'u_weight' else 'positive number'}"
                             f", got {v.strip()}")
        vals[k] = x
    return Objective(**vals)


def run_score(row: Mapping[str, Any], obj: Objective) -> float:
    """``J`` of one run's summary row (:func:`gcs.study.flight.summary_row`), or, for a run
    that trips safety, ends early, fails or limit-cycles, :data:`WORST` plus its ``J``
    (capped at :data:`WORST`; :data:`WORST` twice without RMSEs): worse than every run that
    flew cleanly, while the sampler still sees which of two bad runs was less bad."""
    d, y, u = row.get("depth_rmse_m"), row.get("yaw_rmse_deg"), row.get("u_rms")
    j = WORST if d is None or y is None or u is None else min(
        WORST, d / obj.depth_norm_m + y / obj.yaw_norm_deg + obj.u_weight * u)
    if (row.get("error") is not None or row.get("end_reason") != "mission complete" or row.get("safety_events")
            or row.get("limit_cycle") or j >= WORST):
        return WORST + j
    return j


def is_worst(score: float) -> bool:
    """True for a score :func:`run_score` gives a run that did not fly cleanly."""
    return score >= WORST


def trial_value(scores: Sequence[float]) -> float:
    """The mean of a trial's run scores (:data:`WORST` for no runs)."""
    return sum(scores) / len(scores) if scores else WORST
