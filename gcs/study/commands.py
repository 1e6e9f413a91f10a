"""The ``gcs sweep`` and ``gcs tune`` subcommands: their arguments, checked into options.

Only argparse is imported here (``gcs --version`` stays fast); the study modules load when
a command runs. Every bad argument is a :class:`~gcs.errors.UsageError` (one line, exit 2)
before any run starts.
"""

from __future__ import annotations

import argparse
import os
import shlex
from pathlib import Path
from typing import TYPE_CHECKING, Any

from gcs.errors import UsageError

if TYPE_CHECKING:
    from gcs.profile.plant import Plant

__all__ = ["add_parsers", "cmd_sweep", "cmd_tune", "plant_arg", "plant_of"]


def plant_arg(p: argparse.ArgumentParser, under: str) -> None:
    """``--plant FILE``, for the commands that fly the simulator (not ``run`` or ``tui``: a vehicle is its own
    plant); ``under``: the options that still win over it."""
    p.add_argument("--plant", default=None, metavar="FILE",
                   help="fly an identified plant: a YAML file of sim.vehicle and/or sim.thrusters values (as gcs "
                        f"identify writes them) set over the profile's; {under}")


def plant_of(args: argparse.Namespace) -> Plant | None:
    """The ``--plant`` file, read (its shape checked; a bad one is a ProfileError, one line)."""
    from gcs.profile import load_plant

    return load_plant(args.plant) if args.plant else None


def _where_args(p: argparse.ArgumentParser) -> None:
    p.add_argument("--workers", type=int, default=None, help="local processes (default: CPU count)")
    p.add_argument("--scheduler", default=None, metavar="tcp://HOST:PORT",
                   help="run on a Dask cluster instead (dask scheduler / dask worker; the 'cluster' extra)")
    p.add_argument("--vary", action="append", default=[], metavar="KEY=V1,V2",
                   help="values to vary, as --set reads them; xF = F times the profile's value (repeatable)")
    p.add_argument("--set", action="append", default=[], metavar="KEY=VALUE", help="override in every run")
    plant_arg(p, "--set and --vary win")
    p.add_argument("--seeds", type=int, default=1, help="seeds 0..N-1 per combination (sim.seed)")
    p.add_argument("--no-plots", action="store_true", help="skip the PNG figures")
    p.add_argument("--quiet", action="store_true", help="no progress bar")


def add_parsers(sub: Any) -> None:
    """Add ``sweep`` and ``tune`` to the ``gcs`` subparsers."""
    sw = sub.add_parser("sweep", help="dry-run profiles x every --vary combination x seeds in parallel")
    sw.add_argument("profiles", nargs="+")
    sw.add_argument("--out", default=None, help="the sweep directory (default: reports/sweep-<time>)")
    _where_args(sw)

    tu = sub.add_parser("tune", help="search a profile's controller gains with Optuna (the 'tune' extra)")
    tu.add_argument("profile")
    tu.add_argument("--trials", type=int, required=True, help="trials in this study (a resumed one: in total)")
    tu.add_argument("--seed", type=int, default=0, help="the sampler's seed (reproducible trials)")
    tu.add_argument("--sampler", choices=("tpe", "cmaes"), default="tpe", help="Optuna sampler (default: TPE)")
    tu.add_argument("--objective", default=None, metavar="K=V,...",
                    help="objective weights, e.g. u_weight=0.5,depth_norm_m=0.02,yaw_norm_deg=2")
    tu.add_argument("--out", default=None, help="the study directory (default: reports/tune-<time>)")
    tu.add_argument("--resume", action="store_true", help="continue the study already in --out")
    _where_args(tu)


def _common(args: argparse.Namespace) -> tuple[dict[str, Any], list[Any]]:
    from gcs.profile import parse_overrides
    from gcs.study.grid import parse_vary

    paths = args.profiles if hasattr(args, "profiles") else [args.profile]
    for p in paths:
        if not os.path.isfile(p):
            raise UsageError(f"{p}: no such profile file")
    if args.seeds is None or args.seeds < 1:
        raise UsageError(f"--seeds must be at least 1, got {args.seeds}")
    if args.workers is not None and args.workers < 1:
        raise UsageError(f"--workers must be at least 1, got {args.workers}")
    if args.workers is not None and args.scheduler is not None:
        raise UsageError("give --workers (local processes) or --scheduler (a Dask cluster), not both")
    try:
        sets = parse_overrides(args.set)
    except ValueError as exc:
        raise UsageError(f"--set: {exc}") from None
    return sets, [parse_vary(v) for v in args.vary]


def _command(args: argparse.Namespace) -> str:
    return shlex.join(["gcs", *getattr(args, "argv", [])])


def cmd_sweep(args: argparse.Namespace) -> int:
    from gcs.report.build import stamp_dir
    from gcs.study.sweep import SweepOptions, group_label, run_sweep

    sets, varies = _common(args)
    out = args.out or str(stamp_dir(Path("reports"), "sweep"))
    opts = SweepOptions(tuple(args.profiles), tuple(varies), args.seeds, sets, args.workers, args.scheduler,
                        out, not args.no_plots, _command(args), plant_of(args))
    res = run_sweep(opts, progress=not args.quiet)
    several = len({g["profile"] for g in res.groups}) > 1
    for g in res.groups:
        d, y, u = g["depth_rmse_m"]["mean"], g["yaw_rmse_deg"]["mean"], g["u_rms"]["mean"]
        print(f"{group_label(g, several)}: depth RMSE {'—' if d is None else f'{d * 100:.2f} cm'}, "
              f"yaw RMSE {'—' if y is None else f'{y:.2f} deg'}, u_rms {'—' if u is None else f'{u:.3f}'} "
              f"({len(g['seeds'])} runs)")
    n = len(res.rows)
    print(f"{n} runs in {res.wall_s:.1f} s on {res.where}; summary: {res.out_dir / 'summary.json'}")
    return 1 if res.failures else 0


def cmd_tune(args: argparse.Namespace) -> int:
    from gcs.report.build import stamp_dir
    from gcs.study.space import parse_objective
    from gcs.study.tune import TuneOptions, run_tune

    sets, varies = _common(args)
    if args.trials is None or args.trials < 1:
        raise UsageError(f"--trials must be at least 1, got {args.trials}")
    if args.resume and not args.out:
        raise UsageError("--resume needs --out DIR (the study directory to continue)")
    out = args.out or str(stamp_dir(Path("reports"), "tune"))
    opts = TuneOptions(args.profile, args.trials, args.seed, args.sampler, parse_objective(args.objective),
                       tuple(varies), args.seeds, sets, args.workers, args.scheduler, out, args.resume,
                       not args.no_plots, _command(args), plant_of(args))
    res = run_tune(opts, progress=not args.quiet)
    print(res.text())
    return 0
