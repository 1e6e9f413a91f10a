"""``gcs sweep``: profiles x every combination of ``--vary`` values x seeds, in parallel.

Writes the sweep directory::

    summary.json   the command, the plant (--plant: path, sha256), versions, where it ran,
                   and one row per run (job order):
                   {profile, params, seed, worker, depth_rmse_m, yaw_rmse_deg, u_rms,
                    converged_depth_s, converged_yaw_s, safety_events, end_reason,
                    limit_cycle, error, run_dir}; and the per-combination statistics
    report.md      per-combination mean +- sd table and a figure (figures/sweep.png)
    runs/<name>_c<k>_seed<n>/   each run's own run directory (profile.yaml, telemetry.csv, ...)

The rows are the same wherever the runs ran (:mod:`gcs.study.flight`): only ``worker``
differs. On a Dask cluster (``--scheduler``) each run's directory is written by the worker
that flew it, at the same path on that worker's file system: on one machine, or with a
shared file system, that is this sweep's ``runs/``; elsewhere the run directories stay on
the workers and summary.json (built from the returned rows) is complete without them.
"""

from __future__ import annotations

import json
import platform
import re
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from functools import partial
from pathlib import Path
from typing import TYPE_CHECKING, Any

from gcs.report.build import json_safe
from gcs.report.metrics import MeanStd, mean_std
from gcs.study.flight import Job, JobResult, fly_job
from gcs.study.grid import GridPoint, Vary, plan_grid
from gcs.study.pool import TaskPool

if TYPE_CHECKING:
    from gcs.profile.plant import Plant

__all__ = ["SweepOptions", "SweepResult", "plan_sweep", "run_sweep", "group_rows", "versions"]


@dataclass(frozen=True)
class SweepOptions:
    """What ``gcs sweep`` runs: profile files, ``--vary`` values, seeds 0..seeds-1, ``--set``
    overrides for every run, local ``workers`` or a Dask ``scheduler``, the output directory,
    and the ``--plant`` every run flies (under ``sets`` and the varied values)."""

    profiles: tuple[str, ...]
    varies: tuple[Vary, ...] = ()
    seeds: int = 1
    sets: Mapping[str, Any] = field(default_factory=dict)
    workers: int | None = None
    scheduler: str | None = None
    out_dir: str = "sweep"
    plots: bool = True
    command: str = "gcs sweep"
    plant: Plant | None = None


@dataclass(frozen=True)
class SweepResult:
    out_dir: Path
    rows: list[dict[str, Any]]
    groups: list[dict[str, Any]]
    wall_s: float
    where: str

    @property
    def failures(self) -> int:
        return sum(1 for r in self.rows if r["error"] is not None)


def _slug(params: Sequence[tuple[str, Any]]) -> str:
    text = "_".join(f"{k.rsplit('.', 1)[-1]}{v:g}" if isinstance(v, float) else f"{k.rsplit('.', 1)[-1]}{v}"
                    for k, v in params)
    return re.sub(r"[^A-Za-z0-9.+-]+", "-", text)[:48].strip("-")


def plan_sweep(opts: SweepOptions) -> list[Job]:
    """The jobs of a sweep, each profile validated (nothing runs)."""
    points: list[GridPoint] = plan_grid(opts.profiles, opts.varies, list(range(opts.seeds)), opts.sets, opts.plant)
    jobs = []
    for p in points:
        slug = _slug(p.params)
        label = f"{p.profile.name}_c{p.index:02d}" + (f"_{slug}" if slug else "")
        tb = p.profile.controller.t_b_s if p.profile.controller.type == "smcft" else None
        jobs.append(Job(p.profile, p.seed, p.params, label, tb))
    return jobs


def versions() -> dict[str, str]:
    """Versions of what computes the numbers (and of the cluster's client, if loaded)."""
    import sys

    import numpy

    from gcs import __version__

    out = {"gcs": __version__, "python": platform.python_version(), "numpy": numpy.__version__}
    for mod in ("pymavlink", "optuna", "distributed"):
        m = sys.modules.get(mod)
        if m is not None and hasattr(m, "__version__"):
            out[mod] = str(m.__version__)
    return out


def _row(r: JobResult) -> dict[str, Any]:
    return {"profile": r.job.name, **r.row}


def _json_params(params: Mapping[str, Any]) -> str:
    return json.dumps(params, sort_keys=True, default=str)


def group_rows(rows: Sequence[dict[str, Any]]) -> list[dict[str, Any]]:
    """Rows of one profile and one combination of values, over seeds: mean +- sd (sample)
    of each number, and counts of runs that ended early, cycled or failed."""
    by: dict[tuple[str, str], list[dict[str, Any]]] = {}
    for r in rows:
        by.setdefault((r["profile"], _json_params(r["params"])), []).append(r)
    out = []
    for (profile, _), rs in by.items():
        stats: dict[str, MeanStd] = {k: mean_std([r[k] for r in rs]) for k in
                                     ("depth_rmse_m", "yaw_rmse_deg", "u_rms", "converged_depth_s", "converged_yaw_s")}
        out.append({"profile": profile, "params": rs[0]["params"], "seeds": [r["seed"] for r in rs], **stats,
                    "ended_early": sum(1 for r in rs if r["end_reason"] != "mission complete"),
                    "limit_cycles": sum(1 for r in rs if r["limit_cycle"]),
                    "safety_trips": sum(1 for r in rs if r["safety_events"]),
                    "errors": sum(1 for r in rs if r["error"] is not None)})
    return out


def _ms(st: MeanStd, digits: int, scale: float = 1.0) -> str:
    if st["mean"] is None:
        return "—"
    if st["std"] is None:
        return f"{st['mean'] * scale:.{digits}f}"
    return f"{st['mean'] * scale:.{digits}f} ± {st['std'] * scale:.{digits}f}"


def group_label(g: Mapping[str, Any], several_profiles: bool) -> str:
    """``"paper-pid: sim.vehicle.mass=9.2"``: what sets this combination apart."""
    vals = ", ".join(f"{k}={v:g}" if isinstance(v, float) else f"{k}={v}" for k, v in g["params"].items())
    return (f"{g['profile']}: {vals}" if vals else g["profile"]) if several_profiles else (vals or g["profile"])


def render_report(opts: SweepOptions, groups: list[dict[str, Any]], rows: list[dict[str, Any]], where: str,
                  wall_s: float, figure: str | None) -> str:
    """The text of ``report.md`` (pure)."""
    several = len({g["profile"] for g in groups}) > 1
    L = ["# Sweep report", "", f"Made by `{opts.command}`.", "",
         f"{len(rows)} runs ({len(groups)} combinations x seeds {', '.join(str(s) for s in range(opts.seeds))}) on "
         f"{where} in {wall_s:.1f} s. Numbers are the app's own (metrics.json): RMSE after t_b for SMC-FT, "
         "from the first crossing of the reference for PID and the asymptotic SMC (NOTES 7); convergence: "
         "inside 2 cm / 2 deg to the end; u_rms is eq. (40). Mean ± sample standard deviation over seeds.", "",
         "| combination | runs | depth RMSE (cm) | yaw RMSE (deg) | u_rms | depth converged (s) "
         "| heading converged (s) | ended early | limit cycle | safety trips | failed |",
         "|---|---|---|---|---|---|---|---|---|---|---|"]
    if opts.plant is not None:  # after the command: the file may change later, its hash says which one flew
        L[4:4] = [f"Flown for plant: {opts.plant.label}.", ""]
    for g in groups:
        n = len(g["seeds"])
        L.append(f"| {group_label(g, several)} | {n} | {_ms(g['depth_rmse_m'], 2, 100.0)} | "
                 f"{_ms(g['yaw_rmse_deg'], 2)} | {_ms(g['u_rms'], 3)} | {_ms(g['converged_depth_s'], 2)} | "
                 f"{_ms(g['converged_yaw_s'], 2)} | {g['ended_early']} | {g['limit_cycles']} | "
                 f"{g['safety_trips']} | {g['errors']} |")
    L.append("")
    if figure:
        L += ["![depth and heading RMSE per combination](" + figure + ")", ""]
    errors = [r for r in rows if r["error"]]
    if errors:
        L += ["## Failed runs", ""] + [f"- {r['profile']} {r['params']} seed {r['seed']}: {r['error']}"
                                        for r in errors] + [""]
    return "\n".join(L)


def run_sweep(opts: SweepOptions, progress: bool = True) -> SweepResult:
    """Plan (validate), fly every job with the one job runner, write the sweep directory.

    Raises
    ------
    gcs.errors.ProfileError, gcs.errors.UsageError
        A combination that does not load, a bad ``--vary``, an unreachable scheduler:
        before any run starts.
    """
    import time

    jobs = plan_sweep(opts)
    out = Path(opts.out_dir)
    runs_dir = out / "runs"
    with TaskPool(opts.workers, opts.scheduler) as pool:
        where = pool.where
        runs_dir.mkdir(parents=True, exist_ok=True)
        t0 = time.perf_counter()
        results = pool.map(partial(fly_job, runs_dir=str(runs_dir.resolve())), jobs, progress=progress)
        wall = time.perf_counter() - t0
    rows = [_row(r) for r in results]
    groups = group_rows(rows)
    figure = None
    if opts.plots:
        from gcs.report import figures

        if figures.available():
            several = len({g["profile"] for g in groups}) > 1
            if figures.fig_sweep([group_label(g, several) for g in groups], groups, out / "figures" / "sweep.png"):
                figure = "figures/sweep.png"
    summary = {"command": opts.command, "plant": None if opts.plant is None else opts.plant.record(),
               "versions": versions(), "where": where, "wall_s": wall, "runs": rows, "groups": groups}
    (out / "summary.json").write_text(json.dumps(json_safe(summary), indent=2, allow_nan=False) + "\n",
                                      encoding="utf-8")
    (out / "report.md").write_text(render_report(opts, groups, rows, where, wall, figure), encoding="utf-8")
    return SweepResult(out, rows, groups, wall, where)
