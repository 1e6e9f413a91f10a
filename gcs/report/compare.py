"""``gcs compare``: dry-run profiles x t_b sweep x seeds in parallel processes, then report.

Each combination is one dry run (lock step against the in-process simulator) in its own
process, writing its own run directory ``<out>/compare-<time>/runs/<name>_tb<t_b>_seed<n>``;
the report (:mod:`gcs.report.build`) is then built from those directories' samples.

The t_b sweep applies to the profiles whose ``controller.type`` is ``smcft``; the others
run once per seed. ``--seeds N`` runs ``sim.seed`` = 0..N-1: the seed drives the
simulator's sensor noise and, if the profile has ``sim.current_sigma_mps`` > 0, its
current fluctuation; no disturbance is added that the profile does not ask for.
"""

from __future__ import annotations

import math
import os
import shutil
import sys
import time
from dataclasses import dataclass
from functools import partial
from pathlib import Path
from typing import TYPE_CHECKING, Any

from gcs.errors import ReportError
from gcs.report.build import Group, group_runs, stamp_dir, write_report
from gcs.report.runs import load_run
from gcs.study.flight import Job, JobResult, fly_job
from gcs.study.pool import TaskPool

if TYPE_CHECKING:
    from gcs.profile.plant import Plant

__all__ = ["Job", "JobResult", "CompareOptions", "CompareResult", "parse_tb_list", "plan_jobs", "run_jobs",
           "run_compare"]


def parse_tb_list(text: str | None) -> list[float] | None:
    """``"2.5,5,10,20"`` -> [2.5, 5.0, 10.0, 20.0] (s); None stays None.

    Raises
    ------
    ValueError
        An empty item, a non-number, or a value that is not finite and > 0.
    """
    if text is None:
        return None
    out: list[float] = []
    for item in str(text).split(","):
        item = item.strip()
        try:
            v = float(item)
        except ValueError:
            raise ValueError(f"--tb: {item!r} is not a number (expected e.g. 2.5,5,10,20)") from None
        if not (math.isfinite(v) and v > 0):
            raise ValueError(f"--tb: t_b must be a positive number of seconds, got {item}")
        if v not in out:
            out.append(v)
    if not out:
        raise ValueError("--tb: no values")
    return out


def plan_jobs(profiles: list[str], tbs: list[float] | None = None, seeds: int = 1, rate_hz: float | None = None,
              duration_s: float | None = None, plant: Plant | None = None) -> list[Job]:
    """Every combination, each profile loaded (validated) with its overrides here, flying ``plant`` (if any)
    under them.

    Raises
    ------
    gcs.profile.ProfileError
        A profile, or a combination (e.g. a t_b longer than the mission), that does not load.
    """
    from gcs.profile import load_with_plant

    base: dict[str, Any] = {}
    if rate_hz is not None:
        base["loop.rate_hz"] = rate_hz
    if duration_s is not None:
        base["mission.duration_s"] = duration_s
    jobs: list[Job] = []
    for path in profiles:
        p = load_with_plant(path, plant, base)
        sweep: list[float | None] = list(tbs) if (p.controller.type == "smcft" and tbs) else [
            p.controller.t_b_s if p.controller.type == "smcft" else None]
        for tb in sweep:
            for seed in range(seeds):
                ov = dict(base)
                ov["sim.seed"] = seed
                if tb is not None and p.controller.type == "smcft":
                    ov["controller.t_b_s"] = tb
                # validated here, before any process starts; the worker gets the profile itself
                prof = load_with_plant(path, plant, ov)
                label = p.name if tb is None else f"{p.name}_tb{tb:g}"
                jobs.append(Job(prof, seed, (), label, tb))
    return jobs


def run_jobs(jobs: list[Job], runs_dir: str | Path, n_jobs: int | None = None, progress: bool = True,
             scheduler: str | None = None) -> list[JobResult]:
    """Fly ``jobs`` into ``runs_dir`` with the one job runner (:class:`gcs.study.pool.TaskPool`):
    ``n_jobs`` local processes (default: the CPU count; 1 = serially in this process) or a
    Dask ``scheduler``; a progress bar on stderr. Results in the order of ``jobs``."""
    Path(runs_dir).mkdir(parents=True, exist_ok=True)
    n = None if scheduler else max(1, min(n_jobs or os.cpu_count() or 1, len(jobs) or 1))
    with TaskPool(n, scheduler) as pool:
        return pool.map(partial(fly_job, runs_dir=str(runs_dir)), jobs, progress=progress)


@dataclass(frozen=True)
class CompareOptions:
    """What ``gcs compare`` runs: the typed form of its command line.

    Attributes
    ----------
    profiles : tuple of str
        Profile files, each checked to exist by the caller.
    tbs : tuple of float or None
        The SMC-FT t_b sweep (s, each > 0); None keeps each profile's own t_b.
    seeds : int
        Seeds per combination (``sim.seed`` = 0..seeds-1), >= 1.
    rate_hz, duration_s : float or None
        Overrides of ``loop.rate_hz`` (Hz) and ``mission.duration_s`` (s).
    out_dir : str
        The ``compare-<time>`` directory goes under here.
    jobs : int or None
        Parallel processes (None: the CPU count).
    scheduler : str or None
        A Dask scheduler (``tcp://HOST:PORT``) to run on instead of local processes.
    plots : bool
        Draw the PNG figures.
    plant : gcs.profile.Plant or None
        A plant overlay every run flies (``--plant``), recorded in the report.
    """

    profiles: tuple[str, ...]
    tbs: tuple[float, ...] | None = None
    seeds: int = 1
    rate_hz: float | None = None
    duration_s: float | None = None
    out_dir: str = "reports"
    jobs: int | None = None
    plots: bool = True
    scheduler: str | None = None
    plant: Plant | None = None

    @property
    def command(self) -> str:
        """The command line that asks for this comparison (shown in the report)."""
        parts = ["gcs compare", *[str(p) for p in self.profiles]]
        if self.tbs:
            parts.append("--tb " + ",".join(f"{v:g}" for v in self.tbs))
        if self.seeds != 1:
            parts.append(f"--seeds {self.seeds}")
        for flag, v in (("--rate", self.rate_hz), ("--duration", self.duration_s), ("--jobs", self.jobs),
                        ("--scheduler", self.scheduler)):
            if v is not None:
                parts.append(f"{flag} {v:g}" if isinstance(v, float) else f"{flag} {v}")
        if not self.plots:
            parts.append("--no-plots")
        if self.plant is not None:
            parts.append(f"--plant {self.plant.path}")
        return " ".join(parts)


@dataclass(frozen=True)
class CompareResult:
    """What a comparison produced: its groups, the report, the run results and wall time (s)."""

    groups: list[Group]
    report_md: Path
    results: list[JobResult]
    failures: list[str]
    wall_s: float

    @property
    def hard_failures(self) -> int:
        """Runs that raised (the others, even those that ended early, are in the report)."""
        return sum(1 for r in self.results if r.error is not None)


def run_compare(opts: CompareOptions, progress: bool = True) -> CompareResult:
    """Dry-run every combination of ``opts`` in parallel and write the report.

    Raises
    ------
    gcs.errors.ProfileError
        A profile or combination that does not load (nothing has run yet).
    gcs.errors.ReportError
        No run completed (the comparison directory is removed).
    """
    jobs = plan_jobs(list(opts.profiles), list(opts.tbs) if opts.tbs else None, opts.seeds, opts.rate_hz,
                     opts.duration_s, opts.plant)
    if opts.tbs and not any(j.controller == "smcft" for j in jobs):
        print("gcs: note: --tb applies to smcft profiles only, and none was given", file=sys.stderr)
    out = stamp_dir(Path(opts.out_dir), "compare")
    t0 = time.perf_counter()
    results = run_jobs(jobs, out / "runs", opts.jobs, progress, opts.scheduler)
    wall = time.perf_counter() - t0
    failures = []
    runs = []
    for r in results:
        if r.error is not None or r.run_dir is None:
            failures.append(f"{r.job.dir_name}: {r.error or 'no run directory'}")
            continue
        if r.reason != "mission complete":
            failures.append(f"{r.job.dir_name}: ended with '{r.reason}' (its samples are still reported)")
        try:
            runs.append(load_run(r.run_dir))
        except ReportError as exc:
            failures.append(f"{r.job.dir_name}: {exc}")
    if not runs:
        shutil.rmtree(out, ignore_errors=True)
        raise ReportError("no run completed: " + "; ".join(failures)[:300])
    groups = group_runs(runs)
    md = write_report(groups, out, plots=opts.plots, title="Comparison report", command=opts.command,
                      failures=failures, plant=opts.plant)
    return CompareResult(groups, md, results, failures, wall)
