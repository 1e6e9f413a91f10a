"""``gcs tune``: Optuna searches a profile's controller gains (:mod:`gcs.study.space`).

The study lives in the output directory (``study.journal``, Optuna's journal file storage):
a stopped tune continues with ``--resume`` (same ``--out``), and several ``gcs tune --resume``
processes on one machine (or on a shared file system) can feed one study at once.

Trials are asked in batches of ``ceil(slots / runs per trial)`` (slots: the pool's parallel
runs), every run of the batch (trial x ``--vary`` variant x seed) goes to the one job runner
(:class:`gcs.study.pool.TaskPool`, local or Dask), and the trials are told in trial order.
Trial 0 is the start profile's own gains. Before each batch the sampler is seeded from
``--seed`` and the number of trials completed, so:

* reproducible: the same profile, options, ``--seed`` and batch size give the same trials
  and values, whichever and however many workers ran them (every run is deterministic);
  with one trial per batch (``--workers 1``, or a trial of at least as many runs as
  slots) the batch size is 1 whatever the worker count;
* not reproducible: a different batch size (more slots than runs per trial, e.g.
  ``--workers 2`` against ``--workers 4`` for a one-run trial) gives a different
  sequence, as do several processes sharing one study; wall times and ``worker`` differ.

Writes ``tuned.yaml`` (the start profile with the best gains, dumped by
:func:`gcs.profile.dump_profile`, a header comment with the command, budget, objective,
seed and date), ``trials.csv`` and ``convergence.png``. With ``--plant`` every run flies that
plant overlay (under ``--set``, the gains and the ``--vary`` values), and ``tuned.yaml`` carries
it in its ``sim:`` section (every value is dumped), so it flies the same plant without
``--plant``; its header names the plant's file and hash.
"""

from __future__ import annotations

import csv
import json
import math
import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from datetime import UTC, datetime
from functools import partial
from pathlib import Path
from typing import TYPE_CHECKING, Any

from gcs.errors import UsageError
from gcs.study.flight import Job, fly_job
from gcs.study.grid import Vary, combinations, resolve
from gcs.study.pool import TaskPool
from gcs.study.space import WORST, Gain, Objective, gain_overrides, is_worst, run_score, search_space, trial_value

if TYPE_CHECKING:
    from gcs.profile.plant import Plant

__all__ = ["TuneOptions", "TuneResult", "run_tune"]

_STORAGE = "study.journal"
_STUDY = "gcs-tune"


@dataclass(frozen=True)
class TuneOptions:
    """What ``gcs tune`` runs (the typed form of its command line)."""

    profile: str
    trials: int
    seed: int = 0
    sampler: str = "tpe"
    objective: Objective = field(default_factory=Objective)
    varies: tuple[Vary, ...] = ()
    seeds: int = 1
    sets: Mapping[str, Any] = field(default_factory=dict)
    workers: int | None = None
    scheduler: str | None = None
    out_dir: str = "tune"
    resume: bool = False
    plots: bool = True
    command: str = "gcs tune"
    plant: Plant | None = None


@dataclass(frozen=True)
class TuneResult:
    """The study's outcome: the start (trial 0) and best trials' values and mean numbers."""

    out_dir: Path
    tuned_yaml: Path
    start: dict[str, Any]
    best: dict[str, Any]
    n_trials: int
    runs_per_trial: int
    wall_s: float
    cpu_s: float

    def text(self) -> str:
        def line(name: str, t: Mapping[str, Any]) -> str:
            d, y, u = t.get("depth_rmse_m"), t.get("yaw_rmse_deg"), t.get("u_rms")
            return (f"{name} (trial {t['number']}): objective {t['value']:.4f}; mean depth RMSE "
                    f"{'—' if d is None else f'{d * 100:.2f} cm'}, yaw RMSE {'—' if y is None else f'{y:.2f} deg'}, "
                    f"u_rms {'—' if u is None else f'{u:.3f}'}; {t['worst_runs']} of {self.runs_per_trial} runs worst")
        return "\n".join([line("start", self.start), line("tuned", self.best),
                          f"{self.n_trials} trials x {self.runs_per_trial} runs in {self.wall_s:.1f} s "
                          f"(CPU {self.cpu_s:.1f} s in this process and its local workers); "
                          f"tuned profile: {self.tuned_yaml}"])


def _optuna() -> Any:
    try:
        import optuna
    except ImportError:
        raise UsageError("gcs tune needs Optuna: pip install -e \".[tune]\"") from None
    optuna.logging.set_verbosity(optuna.logging.WARNING)
    return optuna


def _sampler(optuna: Any, kind: str, seed: int, done: int, space: Sequence[Gain], n_trials: int) -> Any:
    s = (seed * 1_000_003 + done) % (2**32)  # a batch's draws depend on these and the trials so far
    if kind == "cmaes":
        x0 = {g.name: g.start for g in space}
        return optuna.samplers.CmaEsSampler(x0=x0, sigma0=1.0, seed=s, n_startup_trials=1)
    return optuna.samplers.TPESampler(seed=s, n_startup_trials=max(4, min(10, n_trials // 3)), multivariate=True,
                                      constant_liar=True)


def _variants(opts: TuneOptions, base: Any) -> list[tuple[tuple[str, Any], ...]]:
    keys = [v.key for v in opts.varies]
    if len(set(keys)) != len(keys):
        raise UsageError("--vary: a key is given twice: give all its values in one --vary")
    return combinations([(v.key, resolve(v, base, opts.profile)) for v in opts.varies])


def _setup(opts: TuneOptions, variants: Sequence[Any]) -> str:
    """What a resumed study must agree with (JSON text); the plant by its bytes' hash, and only when given (a
    study made before ``--plant`` existed still resumes)."""
    plant = {} if opts.plant is None else {"plant_sha256": opts.plant.sha256}
    return json.dumps({"profile": str(Path(opts.profile).resolve()), "sets": dict(opts.sets),
                       "variants": [list(map(list, v)) for v in variants], "seeds": opts.seeds,
                       "objective": opts.objective.text, "sampler": opts.sampler, **plant}, sort_keys=True,
                      default=str)


def _trial_jobs(path: str, base: Any, sets: Mapping[str, Any], params: Mapping[str, float],
                variants: Sequence[tuple[tuple[str, Any], ...]], seeds: int, number: int,
                plant: Plant | None = None) -> list[Job]:
    from gcs.profile import load_with_plant

    gains = gain_overrides(base, params)
    jobs = []
    for vi, var in enumerate(variants):
        for seed in range(seeds):
            prof = load_with_plant(path, plant, {**sets, **gains, **dict(var), "sim.seed": seed})
            jobs.append(Job(prof, seed, var, f"trial{number:04d}_v{vi:02d}"))
    return jobs


def _mean(rows: Sequence[Mapping[str, Any]], key: str) -> float | None:
    vals = [r[key] for r in rows]
    return None if any(v is None for v in vals) or not vals else float(sum(vals) / len(vals))


def _summary(number: int, value: float, rows: Sequence[Mapping[str, Any]], obj: Objective) -> dict[str, Any]:
    return {"number": number, "value": value, "depth_rmse_m": _mean(rows, "depth_rmse_m"),
            "yaw_rmse_deg": _mean(rows, "yaw_rmse_deg"), "u_rms": _mean(rows, "u_rms"),
            "worst_runs": sum(1 for r in rows if is_worst(run_score(r, obj)))}


def run_tune(opts: TuneOptions, progress: bool = True) -> TuneResult:
    """Run (or continue) the study and write its files; see the module docstring.

    Raises
    ------
    gcs.errors.UsageError, gcs.errors.ProfileError
        Bad options, a study directory in the way (or missing, with ``resume``), a resumed
        study made with other options: before anything runs.
    """
    from gcs.profile import load_with_plant

    optuna = _optuna()
    t_wall, t_cpu = time.perf_counter(), _cpu_s()
    base = load_with_plant(opts.profile, opts.plant, opts.sets)  # xF values scale the plant's numbers
    space = search_space(base)
    variants = _variants(opts, base)
    for var in variants:  # every variant validated before anything runs
        _trial_jobs(opts.profile, base, opts.sets, {}, [var], 1, 0, opts.plant)
    out = Path(opts.out_dir)
    store = out / _STORAGE
    if store.exists() and not opts.resume:
        raise UsageError(f"{out}: holds a study already: continue it with --resume, or give another --out")
    if opts.resume and not store.exists():
        raise UsageError(f"--resume: {out} holds no study ({_STORAGE})")
    out.mkdir(parents=True, exist_ok=True)
    from optuna.storages.journal import JournalFileBackend, JournalStorage

    storage = JournalStorage(JournalFileBackend(str(store)))
    study = optuna.create_study(study_name=_STUDY, storage=storage, direction="minimize", load_if_exists=True)
    setup = _setup(opts, variants)
    if "setup" in study.user_attrs and study.user_attrs["setup"] != setup:
        raise UsageError(f"--resume: the study in {out} was made with other options "
                         f"({study.user_attrs['setup'][:200]})")
    study.set_user_attr("setup", setup)
    dists = {g.name: optuna.distributions.FloatDistribution(g.low, g.high, log=True) for g in space}
    state = optuna.trial.TrialState
    # Trials left RUNNING by a tune stopped mid-batch stay so (another process sharing the
    # study may be flying them); only COMPLETE trials count towards --trials.
    if not study.trials:
        study.enqueue_trial({g.name: g.start for g in space})
    per_trial = len(variants) * opts.seeds
    with TaskPool(opts.workers, opts.scheduler) as pool:
        batch = max(1, math.ceil(pool.slots / per_trial))
        while (done := len(study.get_trials(deepcopy=False, states=(state.COMPLETE,)))) < opts.trials:
            n = min(batch, opts.trials - done)
            study.sampler = _sampler(optuna, opts.sampler, opts.seed, done, space, opts.trials)
            asked = [study.ask(dists) for _ in range(n)]
            jobs = [j for tr in asked for j in _trial_jobs(opts.profile, base, opts.sets, tr.params, variants,
                                                            opts.seeds, tr.number, opts.plant)]
            if progress:
                print(f"\rtrials {done}..{done + n - 1} of {opts.trials}", end="", flush=True)
            results = pool.map(partial(fly_job, runs_dir=None), jobs, progress=False)
            for k, tr in enumerate(asked):
                rows = [r.row for r in results[k * per_trial:(k + 1) * per_trial]]
                value = trial_value([run_score(r, opts.objective) for r in rows])
                s = _summary(tr.number, value, rows, opts.objective)
                for key in ("depth_rmse_m", "yaw_rmse_deg", "u_rms", "worst_runs"):
                    tr.set_user_attr(key, s[key])
                study.tell(tr, value)
    cpu = _cpu_s() - t_cpu  # after the pool closed: its processes are reaped, their CPU counted
    if progress:
        print()
    return _write(opts, study, space, base, per_trial, time.perf_counter() - t_wall, cpu)


def _cpu_s() -> float:
    """CPU time (s) of this process and its finished child processes (the local workers)."""
    import resource

    me, kids = resource.getrusage(resource.RUSAGE_SELF), resource.getrusage(resource.RUSAGE_CHILDREN)
    return me.ru_utime + me.ru_stime + kids.ru_utime + kids.ru_stime


def _trial_dict(t: Any) -> dict[str, Any]:
    return {"number": t.number, "value": t.value, **{k: t.user_attrs.get(k) for k in
                                                      ("depth_rmse_m", "yaw_rmse_deg", "u_rms", "worst_runs")}}


def _write(opts: TuneOptions, study: Any, space: Sequence[Gain], base: Any, per_trial: int, wall_s: float,
           cpu_s: float) -> TuneResult:
    import optuna

    from gcs.profile import dump_profile, load_profile, load_with_plant

    out = Path(opts.out_dir)
    trials = [t for t in study.trials if t.state == optuna.trial.TrialState.COMPLETE]
    start = next((t for t in trials if t.number == 0), trials[0])
    best = min(trials, key=lambda t: (t.value, t.number))
    with open(out / "trials.csv", "w", newline="", encoding="utf-8") as fh:
        w = csv.writer(fh)
        w.writerow(["trial", "value", "depth_rmse_m", "yaw_rmse_deg", "u_rms", "worst_runs", *[g.name for g in space]])
        for t in trials:
            d = _trial_dict(t)
            w.writerow([t.number, repr(t.value), *[repr(d[k]) if d[k] is not None else "" for k in
                                                    ("depth_rmse_m", "yaw_rmse_deg", "u_rms")],
                        d["worst_runs"], *[repr(t.params.get(g.name)) for g in space]])
    if opts.plots:
        from gcs.report import figures

        if figures.available():
            figures.fig_convergence([t.value for t in trials], WORST, out / "convergence.png",
                                    f"gcs tune {Path(opts.profile).name}: {len(trials)} trials x {per_trial} runs")
    tuned = load_with_plant(opts.profile, opts.plant, {**opts.sets, **gain_overrides(base, best.params)})
    st, bt = _trial_dict(start), _trial_dict(best)

    def nums(t: Mapping[str, Any]) -> str:
        d, y, u = t["depth_rmse_m"], t["yaw_rmse_deg"], t["u_rms"]
        return (f"objective {t['value']:.4f}, depth RMSE {'-' if d is None else f'{d * 100:.2f} cm'}, heading RMSE "
                f"{'-' if y is None else f'{y:.2f} deg'}, u_rms {'-' if u is None else f'{u:.3f}'}, "
                f"{t['worst_runs']} of {per_trial} runs worst")

    variants = "; ".join(f"{v.key} in {', '.join(getattr(x, 'text', str(x)) for x in v.values)}" for v in opts.varies)
    header = [
        f"# Tuned by gcs tune from {opts.profile} ({datetime.now(UTC).strftime('%Y-%m-%d %H:%M UTC')}):",
        f"#   {opts.command}",
        *([] if opts.plant is None else [f"# tuned for plant: {opts.plant.label}"]),
        f"# Budget: {len(trials)} trials x {per_trial} runs ({opts.seeds} seed(s) x "
        f"{per_trial // opts.seeds} plant variant(s){': ' + variants if variants else ''}); "
        f"sampler {opts.sampler}, --seed {opts.seed}.",
        f"# Objective per run: {opts.objective.text}.",
        f"# Searched: {', '.join(f'{g.name} in [{g.low:.4g}, {g.high:.4g}] (log)' for g in space)}.",
        f"# Start (trial {st['number']}): {nums(st)}.",
        f"# Tuned (trial {bt['number']}): {nums(bt)}.",
        "# Means over the tuning runs, in the embedded simulator "
        + ("as it ships." if opts.plant is None else "flying that plant (the sim: section below holds it)."),
        "",
    ]
    path = out / "tuned.yaml"
    path.write_text("\n".join(header) + dump_profile(tuned), encoding="utf-8")
    load_profile(path)  # what gcs check does: the file must load as written
    return TuneResult(out, path, st, bt, len(trials), per_trial, wall_s, cpu_s)
