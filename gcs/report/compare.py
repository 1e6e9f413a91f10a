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
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import dataclass, field
from pathlib import Path

__all__ = ["Job", "JobResult", "parse_tb_list", "plan_jobs", "run_jobs", "cli_compare"]


@dataclass(frozen=True)
class Job:
    """One dry run: a profile file and the overrides (dotted keys) to load it with."""

    profile_path: str
    overrides: dict = field(default_factory=dict, hash=False)
    name: str = ""
    controller: str = ""
    t_b_s: float | None = None
    seed: int = 0

    @property
    def dir_name(self) -> str:
        tb = "" if self.t_b_s is None else f"_tb{self.t_b_s:g}"
        return f"{self.name}{tb}_seed{self.seed}"


@dataclass
class JobResult:
    job: Job
    run_dir: str | None
    reason: str | None
    error: str | None
    wall_s: float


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
              duration_s: float | None = None) -> list[Job]:
    """Every combination, each profile loaded (validated) with its overrides here.

    Raises
    ------
    gcs.profile.ProfileError
        A profile, or a combination (e.g. a t_b longer than the mission), that does not load.
    """
    from gcs.profile import load_profile

    base: dict = {}
    if rate_hz is not None:
        base["loop.rate_hz"] = rate_hz
    if duration_s is not None:
        base["mission.duration_s"] = duration_s
    jobs: list[Job] = []
    for path in profiles:
        p = load_profile(path, overrides=dict(base) or None)
        sweep: list[float | None] = list(tbs) if (p.controller.type == "smcft" and tbs) else [
            p.controller.t_b_s if p.controller.type == "smcft" else None]
        for tb in sweep:
            for seed in range(seeds):
                ov = dict(base)
                ov["sim.seed"] = seed
                if tb is not None and p.controller.type == "smcft":
                    ov["controller.t_b_s"] = tb
                load_profile(path, overrides=ov)  # validate this combination before any process starts
                jobs.append(Job(str(path), ov, p.name, p.controller.type, tb, seed))
    return jobs


def _run_job(job: Job, runs_dir: str) -> JobResult:
    """Worker: one dry run into ``runs_dir/<job.dir_name>`` (never raises)."""
    t0 = time.perf_counter()
    try:
        from gcs.profile import load_profile
        from gcs.runtime.runner import dry_run

        profile = load_profile(job.profile_path, overrides=job.overrides)
        res = dry_run(profile, out_dir=runs_dir)
        run_dir = res.run_dir
        target = Path(runs_dir) / job.dir_name
        if run_dir is not None and not target.exists():
            run_dir.rename(target)  # a name that says which combination it is
            run_dir = target
        return JobResult(job, None if run_dir is None else str(run_dir), res.reason, None,
                         time.perf_counter() - t0)
    except Exception as exc:  # noqa: BLE001 - a failed run is reported, the others go on
        msg = " ".join(f"{type(exc).__name__}: {exc}".split())
        return JobResult(job, None, None, msg, time.perf_counter() - t0)


def _bar(done: int, total: int, t0: float, width: int = 30) -> str:
    filled = int(width * done / total) if total else width
    return f"\r[{'#' * filled}{'.' * (width - filled)}] {done}/{total} runs  {time.perf_counter() - t0:6.1f} s"


def run_jobs(jobs: list[Job], runs_dir: str | Path, n_jobs: int | None = None, progress: bool = True) -> list[JobResult]:
    """Run ``jobs`` in ``n_jobs`` processes (default: the CPU count; 1 = serially in this
    process), with a text progress bar on stderr. Results in the order of ``jobs``."""
    runs_dir = Path(runs_dir)
    runs_dir.mkdir(parents=True, exist_ok=True)
    n = max(1, min(n_jobs or os.cpu_count() or 1, len(jobs) or 1))
    t0 = time.perf_counter()
    results: dict[int, JobResult] = {}

    def tick() -> None:
        if progress:
            sys.stderr.write(_bar(len(results), len(jobs), t0))
            sys.stderr.flush()

    tick()
    if n == 1:
        for i, job in enumerate(jobs):
            results[i] = _run_job(job, str(runs_dir))
            tick()
    else:
        with ProcessPoolExecutor(max_workers=n) as pool:
            futs = {pool.submit(_run_job, job, str(runs_dir)): i for i, job in enumerate(jobs)}
            for fut in as_completed(futs):
                results[futs[fut]] = fut.result()
                tick()
    if progress:
        sys.stderr.write("\n")
    return [results[i] for i in range(len(jobs))]


def _command(args) -> str:  # noqa: ANN001
    parts = ["gcs compare", *[str(p) for p in args.profiles]]
    if args.tb:
        parts.append(f"--tb {args.tb}")
    if args.seeds != 1:
        parts.append(f"--seeds {args.seeds}")
    for flag, v in (("--rate", args.rate), ("--duration", args.duration), ("--jobs", args.jobs)):
        if v is not None:
            parts.append(f"{flag} {v:g}" if isinstance(v, float) else f"{flag} {v}")
    if args.no_plots:
        parts.append("--no-plots")
    return " ".join(parts)


def cli_compare(args) -> int:  # noqa: ANN001
    """``gcs compare PROFILE... [--tb LIST] [--seeds N] [--rate HZ] [--duration S] [--out DIR]
    [--jobs N] [--no-plots]``.

    Returns 0 when every run completed and the report is written, 1 if some runs failed
    (the report is still written from the others).

    Raises
    ------
    gcs.cli.UsageError
        Bad arguments (one line; exit 2).
    gcs.profile.ProfileError
        A profile or combination that does not load.
    """
    from gcs.cli import UsageError
    from gcs.report.build import _stamp_dir, group_runs, headline_text, write_report
    from gcs.report.runs import NotARunDir, load_run

    for p in args.profiles:
        if not Path(p).is_file():
            raise UsageError(f"{p}: no such profile file")
    try:
        tbs = parse_tb_list(args.tb)
    except ValueError as exc:
        raise UsageError(str(exc)) from None
    if args.seeds is None or args.seeds < 1:
        raise UsageError(f"--seeds must be at least 1, got {args.seeds}")
    if args.jobs is not None and args.jobs < 1:
        raise UsageError(f"--jobs must be at least 1, got {args.jobs}")
    for flag, v in (("--rate", args.rate), ("--duration", args.duration)):
        if v is not None and not (math.isfinite(v) and v > 0):
            raise UsageError(f"{flag} must be a positive number, got {v:g}")
    jobs = plan_jobs(list(args.profiles), tbs, args.seeds, args.rate, args.duration)
    if tbs and not any(j.controller == "smcft" for j in jobs):
        print("gcs: note: --tb applies to smcft profiles only, and none was given", file=sys.stderr)
    out = _stamp_dir(Path(args.out), "compare")
    runs_dir = out / "runs"
    t0 = time.perf_counter()
    results = run_jobs(jobs, runs_dir, args.jobs)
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
        except NotARunDir as exc:
            failures.append(f"{r.job.dir_name}: {exc}")
    if not runs:
        shutil.rmtree(out, ignore_errors=True)
        raise UsageError("no run completed: " + "; ".join(failures)[:300])
    groups = group_runs(runs)
    md = write_report(groups, out, plots=not args.no_plots, title="Comparison report",
                      command=_command(args), failures=failures)
    print(headline_text(groups))
    print(f"{len(results)} runs in {wall:.1f} s ({len(results) / wall:.2f} runs/s); report: {md}")
    for f in failures:
        print(f"gcs: {f}", file=sys.stderr)
    hard = [r for r in results if r.error is not None]
    return 1 if hard else 0
