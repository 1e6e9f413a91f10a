"""One dry run as a task: a validated profile in, a summary row (and a run directory) out.

The task (:func:`fly_job`) is what every study runs, locally or on a Dask worker: it is
handed the :class:`~gcs.profile.Profile` itself (validated by the caller, pickled), so a
worker needs no profile file, and it never raises (a failed run is a row with ``error``).
The row's numbers are the app's own (:func:`gcs.runtime.runner.compute_metrics`, the RMSE
windows of NOTES 7) plus the limit-cycle verdict (:mod:`gcs.study.limitcycle`); they depend
only on the profile (its ``sim.seed`` included): the lock-step dry run has no wall clock in
it, so a row is the same wherever it ran. Only ``worker`` (who ran it) and ``wall_s`` differ.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from gcs.study.limitcycle import OSC_RMS, is_limit_cycle, oscillation
from gcs.study.pool import worker_id

if TYPE_CHECKING:
    from gcs.profile import Profile
    from gcs.runtime.runner import RunResult

__all__ = ["Job", "JobResult", "fly_job", "summary_row", "ROW_NUMBERS"]

#: The numbers of a row that must agree wherever it ran (``worker`` and ``wall_s`` may not).
ROW_NUMBERS = ("depth_rmse_m", "yaw_rmse_deg", "u_rms", "converged_depth_s", "converged_yaw_s",
               "safety_events", "end_reason", "limit_cycle", "error")

_Z, _YAW = 2, 5


@dataclass(frozen=True)
class Job:
    """One dry run: the validated profile and what names it.

    Attributes
    ----------
    profile : gcs.profile.Profile
        As it will fly (overrides applied, ``sim.seed`` set).
    seed : int
        Its ``sim.seed``.
    params : tuple of (str, value)
        The values this job varies (dotted key, value as set), shown in reports.
    label : str
        Run directory stem (``<label>_seed<n>``); the profile's name when empty.
    t_b_s : float or None
        SMC-FT t_b (s), None for the other laws.
    """

    profile: Profile = field(hash=False, compare=False)
    seed: int = 0
    params: tuple[tuple[str, Any], ...] = ()
    label: str = ""
    t_b_s: float | None = None

    @property
    def name(self) -> str:
        return str(self.profile.name)

    @property
    def controller(self) -> str:
        return str(self.profile.controller.type)

    @property
    def dir_name(self) -> str:
        return f"{self.label or self.name}_seed{self.seed}"


@dataclass
class JobResult:
    """What :func:`fly_job` returns: the run directory (None when not written or failed),
    the end reason, the error (one line) if the run raised, the wall time (s) and the row."""

    job: Job
    run_dir: str | None
    reason: str | None
    error: str | None
    wall_s: float
    row: dict[str, Any] = field(default_factory=dict)


def _f(v: Any) -> float | None:
    return None if v is None or not math.isfinite(float(v)) else float(v)


def _limit_cycle(res: RunResult) -> list[str]:
    """Axes whose error cycles after the RMSE window opens (see :mod:`gcs.study.limitcycle`)."""
    h = res.mission.history
    if len(h["t"]) < 4:
        return []
    t = np.asarray(h["t"], dtype=float)
    err = np.asarray(h["eta"], dtype=float) - np.asarray(h["eta_d"], dtype=float)
    dt = float(np.median(np.diff(t)))
    out = []
    for name, i in (("depth", _Z), ("yaw", _YAW)):
        ax = res.metrics["axes"].get(name)
        if not ax or ax.get("rmse_from_s") is None:
            continue
        e = err[:, i] if i == _Z else (err[:, i] + math.pi) % (2 * math.pi) - math.pi
        after = t >= float(ax["rmse_from_s"]) - 1e-9
        if is_limit_cycle(oscillation(e[after], dt), OSC_RMS[name]):
            out.append(name)
    return out


def summary_row(res: RunResult) -> dict[str, Any]:
    """The numbers of one finished run (SI; degrees where named; None where undefined)."""
    m = res.metrics
    depth, yaw = m["axes"].get("depth", {}), m["axes"].get("yaw", {})
    return {
        "depth_rmse_m": _f(depth.get("rmse_m")),
        "yaw_rmse_deg": _f(yaw.get("rmse_deg")),
        "u_rms": _f(m.get("u_rms")),
        "converged_depth_s": _f(depth.get("convergence_time_s")),
        "converged_yaw_s": _f(yaw.get("convergence_time_s")),
        "safety_events": [dict(e) for e in m.get("safety_events", [])],
        "end_reason": res.reason,
        "limit_cycle": _limit_cycle(res),
    }


def fly_job(job: Job, runs_dir: str | None = None) -> JobResult:
    """One lock-step dry run of ``job``; its run directory ``runs_dir/<job.dir_name>`` when
    ``runs_dir`` is given (none written otherwise). Never raises."""
    t0 = time.perf_counter()
    base: dict[str, Any] = {"params": dict(job.params), "seed": job.seed, "worker": worker_id()}
    try:
        from gcs.runtime.runner import dry_run

        res = dry_run(job.profile, out_dir=runs_dir)
        run_dir = res.run_dir
        if run_dir is not None and runs_dir is not None:
            target = Path(runs_dir) / job.dir_name
            if not target.exists():
                run_dir.rename(target)  # a name that says which combination it is
                run_dir = target
        row = {**base, **summary_row(res), "error": None,
               "run_dir": None if run_dir is None else str(Path(runs_dir or ".").name + "/" + run_dir.name)}
        return JobResult(job, None if run_dir is None else str(run_dir), res.reason, None,
                         time.perf_counter() - t0, row)
    except Exception as exc:  # one run's failure is reported in its row; the others go on
        msg = " ".join(f"{type(exc).__name__}: {exc}".split())
        row = {**base, "depth_rmse_m": None, "yaw_rmse_deg": None, "u_rms": None, "converged_depth_s": None,
               "converged_yaw_s": None, "safety_events": [], "end_reason": None, "limit_cycle": [],
               "error": msg, "run_dir": None}
        return JobResult(job, None, None, msg, time.perf_counter() - t0, row)
