"""Which runs are one configuration: grouping that tells runs apart.

Runs are one group when they share the profile name, the controller, t_b and the loop rate
*and every other profile value* except the replicate's seed and where files go
(:data:`IGNORED`). Among runs of one profile name, the values that differ between them
are named in the group's name (``paper-smcft-tb5 [output.mode=rc_override]``), so a
MANUAL_CONTROL run and an RC-override run of the same profile are two rows, not one row
averaging a 4x difference.
"""

from __future__ import annotations

import json
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

from gcs.report import paper
from gcs.report.metrics import MeanStd, mean_std, run_metrics
from gcs.report.runs import RunData

if TYPE_CHECKING:
    from gcs.profile import Profile

__all__ = ["Group", "group_runs", "flat_values", "differing_keys", "IGNORED", "ORDER"]

#: Profile values that never split a group: the seed (the replicate), the text, where logs go.
IGNORED = ("sim.seed", "description", "logging.")
#: Shown in the group's key already.
_IN_KEY = ("name", "controller.t_b_s", "loop.rate_hz")
ORDER = {"pid": 0, "asmc": 1, "smcft": 2}


def _flatten(d: Mapping[str, Any], prefix: str, out: dict[str, str]) -> None:
    for k, v in d.items():
        key = f"{prefix}{k}"
        if isinstance(v, Mapping):
            _flatten(v, key + ".", out)
        elif not key.startswith(IGNORED):
            out[key] = json.dumps(v, sort_keys=True, default=str)


def flat_values(profile: Profile) -> dict[str, str]:
    """Every value of ``profile`` (as YAML writes it) by dotted key, as comparable text,
    without the :data:`IGNORED` keys."""
    from gcs.profile import profile_to_dict

    out: dict[str, str] = {}
    _flatten(profile_to_dict(profile), "", out)
    return out


def differing_keys(flats: Sequence[Mapping[str, str]]) -> list[str]:
    """Dotted keys whose value is not the same in all of ``flats`` (missing counts as a value)."""
    keys = sorted({k for f in flats for k in f})
    return [k for k in keys if len({f.get(k) for f in flats}) > 1]


@dataclass
class Group:
    """Runs of one configuration over seeds: one profile name, controller, t_b, rate and
    the same other profile values; ``distinct`` names those that set it apart from other
    runs of its profile name (dotted key, value as YAML text)."""

    profile_name: str
    controller: str
    t_b_s: float | None
    rate_hz: float
    runs: list[RunData] = field(default_factory=list)
    metrics: list[dict[str, Any]] = field(default_factory=list)  #: run_metrics of each run
    distinct: tuple[tuple[str, str], ...] = ()

    @property
    def key(self) -> str:
        tb = "" if self.t_b_s is None else f" t_b={self.t_b_s:g}s"
        return f"{self.profile_name}{tb} @{self.rate_hz:g}Hz"

    @property
    def label(self) -> str:
        return paper.gain_label(self.runs[0].profile.controller)

    @property
    def paper_gains(self) -> bool:
        return paper.uses_paper_gains(self.runs[0].profile.controller)

    @property
    def representative(self) -> RunData:
        """The run with the lowest seed (drawn in the per-controller figures)."""
        return min(self.runs, key=lambda r: (r.seed, str(r.run_dir)))

    def stat(self, name: str, axis: str | None = None) -> MeanStd:
        if axis is None:
            return mean_std([m[name] for m in self.metrics])
        return mean_std([m[axis][name] for m in self.metrics])


def group_runs(runs: list[RunData]) -> list[Group]:
    """Groups of runs with equal profile values (see the module docstring), in table order
    (PID, asymptotic SMC, SMC-FT; then name; then t_b). A group's ``profile_name`` is the
    profile's name followed by its distinct values in brackets, when it has any."""
    flats = [flat_values(r.profile) for r in runs]
    by_name: dict[str, list[int]] = {}
    for i, r in enumerate(runs):
        by_name.setdefault(str(r.profile.name), []).append(i)
    groups: dict[tuple[Any, ...], Group] = {}
    for name, idx in by_name.items():
        diff = differing_keys([flats[i] for i in idx])
        shown = [k for k in diff if k not in _IN_KEY]
        for i in idx:
            r = runs[i]
            tb = r.t_b_s if r.controller == "smcft" else None
            values = tuple((k, flats[i].get(k, "\"(absent)\"")) for k in diff)
            k = (name, r.controller, None if tb is None else round(tb, 9), round(r.rate_hz, 9), values)
            if k not in groups:
                distinct = tuple((key, v) for key, v in values if key in shown)
                text = ", ".join(f"{key}={v.strip(chr(34))}" for key, v in distinct)
                groups[k] = Group(f"{name} [{text}]" if text else name, r.controller, tb, r.rate_hz,
                                  distinct=distinct)
            groups[k].runs.append(r)
            groups[k].metrics.append(run_metrics(r))
    return sorted(groups.values(), key=lambda g: (ORDER.get(g.controller, 9), g.profile_name,
                                                   -1.0 if g.t_b_s is None else g.t_b_s, g.rate_hz))
