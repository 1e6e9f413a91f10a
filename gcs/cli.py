"""gcs: a topside control companion for the BlueROV2 (ArduSub over MAVLink).

Commands:
  gcs dry-run PROFILE     the mission against the in-process simulator, faster than real time
  gcs run PROFILE         the mission against a vehicle or SITL (--connect URL), in real time
  gcs check PROFILE       validate a profile (or a plant overlay) and exit
  gcs preflight           check a vehicle against a profile before the dive (changes nothing)
  gcs calibrate-surface   zero the vehicle's depth at the surface (ArduSub's barometer calibration)
  gcs sitl ...            the standalone ArduSub-like simulator (python -m sitl)
  gcs tui                 the operator's terminal UI
  gcs compare PROFILE...  batch comparison (t_b sweep, seeds) with a report
  gcs report RUN_DIR...   the report from existing run directories
  gcs fleet PROFILE...    several vehicles from one process, started at one common t0
  gcs sweep PROFILE...    profiles x --vary grid x seeds, locally or on a Dask cluster
  gcs tune PROFILE        search the controller's gains (Optuna), robust over --vary variants

Exit codes: 0 done, 1 the mission failed (vehicle refused, link lost), 2 bad input.
"""

from __future__ import annotations

import argparse
import contextlib
import logging
import math
import os
import sys
from collections.abc import Callable, Iterator
from typing import TYPE_CHECKING, Protocol

from gcs import vehicle_commands
from gcs.errors import GcsError, PilotError, ProfileError, ReportError, UsageError
from gcs.identify import command as identify_command
from gcs.pilot import pads_command
from gcs.study import commands as study_commands

if TYPE_CHECKING:  # annotations only: importing these at run time would slow `gcs --version`
    import numpy as np
    from numpy.typing import NDArray

    from gcs.pilot import PilotSource
    from gcs.profile import Profile
    from gcs.runtime.runner import LinkOptions


class _Snapshot(Protocol):
    """What the progress line reads of a mission's latest step."""

    @property
    def t_s(self) -> float: ...  # mission time, s
    @property
    def e(self) -> NDArray[np.float64]: ...  # tracking error (6,), m and rad
    @property
    def safety(self) -> str: ...
    @property
    def saturated(self) -> bool: ...


class _Progress(Protocol):
    """The mission object the runner hands to the progress callback."""

    @property
    def snapshot(self) -> _Snapshot: ...
    @property
    def phase(self) -> str: ...


Handler = Callable[[argparse.Namespace], int]


def _flight_args(p: argparse.ArgumentParser) -> None:
    """The options dry-run and run share."""
    p.add_argument("--out", default=None, help="run directories go here (default: the profile's logging.dir)")
    p.add_argument("--faults", default=None, metavar="SPEC",
                   help="inject link faults, e.g. loss=0.3,latency_ms=200,jitter_ms=50,drop=20:5")
    p.add_argument("--fault-seed", type=int, default=0)
    p.add_argument("--key-file", default=None, help="MAVLink 2 signing key file (32 bytes, or hex)")
    p.add_argument("--passphrase-env", default=None, metavar="VAR",
                   help="take the signing passphrase from this environment variable (key = SHA-256)")
    p.add_argument("--setup-signing", action="store_true",
                   help="install the signing key on the vehicle at connect (vehicle must be disarmed)")
    p.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                   help="override a profile value, e.g. --set mission.duration_s=20 (repeatable)")
    p.add_argument("--tb", type=float, default=None, help="override the SMC-FT convergence time t_b (s)")
    p.add_argument("--quiet", action="store_true", help="no progress line")
    p.add_argument("--pilot", default=None, metavar="FILE",
                   help="replay a pilot file's sticks and buttons (a run's pilot.csv; gcs.pilot.replay)")


def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="gcs", description=__doc__.split("\n\n")[0],
                                formatter_class=argparse.RawDescriptionHelpFormatter,
                                epilog="\n".join(__doc__.split("\n\n")[1:]))
    p.add_argument("--version", action="store_true", help="print the version and exit")
    p.add_argument("--debug", action="store_true", help="show tracebacks and debug logs")
    sub = p.add_subparsers(dest="cmd")

    d = sub.add_parser("dry-run", help="fly a profile against the in-process simulator")
    d.add_argument("profile")
    d.add_argument("--seed", type=int, default=None, help="simulator seed (default: the profile's sim.seed)")
    study_commands.plant_arg(d, "--set and --tb win")  # not on run: a vehicle is its own plant
    _flight_args(d)

    r = sub.add_parser("run", help="fly a profile against a vehicle or SITL in real time")
    r.add_argument("profile")
    r.add_argument("--connect", default=None, help="connection URL (default: the profile's connection.url)")
    r.add_argument("--skip-preflight", action="store_true",
                   help="arm without the preflight's fail-level checks (logged in events.log)")
    _flight_args(r)

    pf = sub.add_parser("preflight", help="check the vehicle against a profile before the dive (changes nothing)")
    pf.add_argument("--connect", default=None,
                    help="connection URL (default: the profile's connection.url; sitl: the in-process simulator)")
    pf.add_argument("--profile", default=None, help="the profile to check against (default: the TUI's)")
    pf.add_argument("--json", action="store_true", help="the checklist as JSON, for scripts")
    pf.add_argument("--key-file", default=None, help="MAVLink 2 signing key file (32 bytes, or hex)")
    pf.add_argument("--passphrase-env", default=None, metavar="VAR",
                    help="take the signing passphrase from this environment variable (key = SHA-256)")
    pf.set_defaults(faults=None, fault_seed=0, setup_signing=False)

    cs = sub.add_parser("calibrate-surface",
                        help="at the surface, disarmed: zero the vehicle's depth there (barometer calibration)")
    cs.add_argument("--connect", default=None,
                    help="connection URL (default: the profile's connection.url; sitl: the in-process simulator)")
    cs.add_argument("--profile", default=None, help="the profile whose connection and depth source to use "
                                                    "(default: the TUI's)")
    cs.add_argument("--json", action="store_true", help="what changed as JSON, for scripts")
    cs.add_argument("--key-file", default=None, help="MAVLink 2 signing key file (32 bytes, or hex)")
    cs.add_argument("--passphrase-env", default=None, metavar="VAR",
                    help="take the signing passphrase from this environment variable (key = SHA-256)")
    cs.set_defaults(faults=None, fault_seed=0, setup_signing=False)

    c = sub.add_parser("check", help="validate a profile (or a plant overlay)")
    c.add_argument("profile", nargs="+")

    s = sub.add_parser("sitl", help="run the standalone simulator (same as python -m sitl)", add_help=False)
    s.add_argument("rest", nargs=argparse.REMAINDER)

    cp = sub.add_parser("compare", help="dry-run profiles x t_b sweep x seeds in parallel and write a report")
    cp.add_argument("profiles", nargs="+")
    cp.add_argument("--tb", default=None,
                    help="comma-separated t_b sweep for finite-time controllers, e.g. 2.5,5,10,20")
    cp.add_argument("--seeds", type=int, default=1, help="noise/current seeds per combination")
    cp.add_argument("--rate", type=float, default=None, help="override the loop rate (Hz)")
    cp.add_argument("--duration", type=float, default=None, help="override the mission duration (s)")
    cp.add_argument("--out", default="reports", help="the report directory goes under here")
    cp.add_argument("--jobs", type=int, default=None, help="parallel processes (default: CPU count)")
    cp.add_argument("--scheduler", default=None, metavar="tcp://HOST:PORT", help="run on a Dask cluster instead")
    cp.add_argument("--no-plots", action="store_true", help="skip the PNG figures")
    study_commands.plant_arg(cp, "--tb, --rate and --duration win")

    rp = sub.add_parser("report", help="the same report from existing run directories")
    rp.add_argument("runs", nargs="+")
    rp.add_argument("--out", default=None, help="report directory (default: reports/report-<time>)")
    rp.add_argument("--no-plots", action="store_true")

    fl = sub.add_parser("fleet", help="fly several vehicles from one process, all started at one t0")
    fl.add_argument("profiles", nargs="+", help="one vehicle per profile (a profile's fleet: section adds more)")
    fl.add_argument("--tb", type=float, default=None, help="the common t_b (s) for every vehicle")
    fl.add_argument("--out", default=None, help="the fleet directory (default: the first profile's logging.dir)")
    fl.add_argument("--realtime", action="store_true", help="embedded simulator in real time instead of lock step")
    fl.add_argument("--set", action="append", default=[], metavar="KEY=VALUE", help="override in every profile")

    vehicle_commands.add_parser(sub)  # gcs vehicle list|forget|fit
    identify_command.add_parser(sub)  # gcs identify
    pads_command.add_parser(sub)  # gcs pads [--watch]
    study_commands.add_parsers(sub)  # sweep, tune

    t = sub.add_parser("tui", help="the operator's terminal UI")
    t.add_argument("--connect", default=None, help="vehicle or SITL connection URL")
    t.add_argument("--sitl", action="store_true", help="fly the embedded simulator in real time")
    t.add_argument("--profile", default=None, help="preload a mission profile")
    return p


def _load(path: str, tb: float | None = None, sets: list[str] | None = None, plant: str | None = None) -> Profile:
    from gcs.profile import load_with_plant, parse_overrides

    overrides = parse_overrides(sets or [])
    if tb is not None:
        overrides["controller.t_b_s"] = tb
    return load_with_plant(path, plant, overrides)  # the plant (a file) under --set and --tb


def _link_options(args: argparse.Namespace) -> LinkOptions:
    from gcs.runtime.runner import LinkOptions

    key = None
    if args.key_file or args.passphrase_env:
        from gcs.link.signing import load_key

        passphrase = None
        if args.passphrase_env:
            passphrase = os.environ.get(args.passphrase_env)
            if not passphrase:
                raise UsageError(f"environment variable {args.passphrase_env} is empty or not set")
        try:
            key = load_key(file=args.key_file, passphrase=passphrase)
        except (ValueError, OSError) as exc:
            raise UsageError(f"signing key: {exc}") from None
    if args.faults:
        from gcs.link.faults import parse_spec

        try:
            parse_spec(args.faults)  # a bad spec is a usage error before anything starts
        except ValueError as exc:
            raise UsageError(f"--faults: {exc}") from None
    return LinkOptions(faults=args.faults, fault_seed=args.fault_seed, signing_key=key,
                       setup_signing=args.setup_signing)


@contextlib.contextmanager
def _pilot(args: argparse.Namespace, profile: Profile) -> Iterator[PilotSource | None]:
    """``--pilot FILE``'s replay, else the profile's ``pilot.input`` (a gamepad), else none;
    closed when the run is over."""
    from gcs.pilot.sources import open_pilot

    source, line = open_pilot(profile, args.pilot)
    if line is not None and not args.quiet:
        print(line, file=sys.stderr)
    try:
        yield source
    finally:
        if source is not None:
            source.close()


def _connect_url(text: str) -> str:
    """``--connect URL`` checked by the one endpoint parser (the profile's), so a bad URL is a
    usage error with the same one-line message as in a profile."""
    from gcs.link.endpoint import parse_endpoint

    try:
        parse_endpoint(text)
    except ValueError as exc:
        raise UsageError(f"--connect: {exc}") from None
    return text


def _progress_line(m: _Progress) -> None:
    from gcs.control import YAW, Z  # loaded by the mission already: a dict lookup per line

    s = m.snapshot
    e = s.e
    depth_cm = e[Z] * 100 if math.isfinite(e[Z]) else math.nan
    yaw_deg = math.degrees(e[YAW]) if math.isfinite(e[YAW]) else math.nan
    line = (f"\r t={s.t_s:6.1f}s  {m.phase:<9} depth err {depth_cm:+7.1f} cm  yaw err {yaw_deg:+6.1f} deg"
            f"  safety: {s.safety:<14}{' SATURATED' if s.saturated else '          '}")
    sys.stderr.write(line)
    sys.stderr.flush()


def _cmd_dry_run(args: argparse.Namespace) -> int:
    from gcs.runtime.runner import dry_run, run_summary

    profile = _load(args.profile, args.tb, args.set, args.plant)
    out = args.out if args.out is not None else profile.logging.dir
    with _pilot(args, profile) as pilot:
        res = dry_run(profile, out_dir=out, seed=args.seed, progress=None if args.quiet else _progress_line,
                      opts=_link_options(args), pilot=pilot)
    if not args.quiet:
        sys.stderr.write("\n")
    print(run_summary(res, detail=True))
    return 0 if res.reason == "mission complete" else 1


def _cmd_run(args: argparse.Namespace) -> int:
    from gcs.runtime.runner import run_live, run_summary

    profile = _load(args.profile, args.tb, args.set)
    url = _connect_url(args.connect) if args.connect else profile.connection.url
    if url == "sitl":
        raise UsageError("connection.url is 'sitl' (the in-process simulator): use 'gcs dry-run', "
                         "or pass --connect URL")
    out = args.out if args.out is not None else profile.logging.dir
    with _pilot(args, profile) as pilot:
        res = run_live(profile, url, out_dir=out, progress=None if args.quiet else _progress_line,
                       opts=_link_options(args), preflight=not args.skip_preflight, pilot=pilot)
    if not args.quiet:
        sys.stderr.write("\n")
    print(run_summary(res, detail=True))
    for line in res.notes:
        print(line)
    return 0 if res.reason in ("mission complete", "stopped by operator") else 1


def _profile_and_url(args: argparse.Namespace) -> tuple[Profile, str]:
    """``--profile`` (default: the TUI's) and ``--connect`` (default: its connection.url)."""
    if args.profile is not None:
        profile = _load(args.profile)
    else:
        from gcs.tui.startup import default_profile

        profile = default_profile()
    return profile, _connect_url(args.connect) if args.connect else profile.connection.url


def _cmd_preflight(args: argparse.Namespace) -> int:
    from gcs.preflight.command import main as preflight_main

    profile, url = _profile_and_url(args)
    return preflight_main(profile, url, _link_options(args), as_json_output=args.json)


def _cmd_calibrate_surface(args: argparse.Namespace) -> int:
    from gcs.calibrate import main as calibrate_main

    profile, url = _profile_and_url(args)
    return calibrate_main(profile, url, _link_options(args), as_json_output=args.json)


def _cmd_check(args: argparse.Namespace) -> int:
    from gcs.profile import check_line
    from gcs.tui.startup import default_profile
    for path in args.profile:  # a plant overlay (the one key sim) is checked on the TUI's default profile
        print(check_line(path, _load, default_profile))
    return 0


def _cmd_sitl(args: argparse.Namespace) -> int:
    from sitl.__main__ import main as sitl_main

    return int(sitl_main(args.rest) or 0)


def _cmd_compare(args: argparse.Namespace) -> int:
    from gcs.report.build import headline_text
    from gcs.report.compare import CompareOptions, parse_tb_list, run_compare

    for p in args.profiles:
        if not os.path.isfile(p):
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
    opts = CompareOptions(profiles=tuple(args.profiles), tbs=None if tbs is None else tuple(tbs), seeds=args.seeds,
                          rate_hz=args.rate, duration_s=args.duration, out_dir=args.out, jobs=args.jobs,
                          plots=not args.no_plots, scheduler=args.scheduler, plant=study_commands.plant_of(args))
    res = run_compare(opts)
    n = len(res.results)
    print(headline_text(res.groups))
    print(f"{n} runs in {res.wall_s:.1f} s ({n / res.wall_s:.2f} runs/s); report: {res.report_md}")
    for f in res.failures:
        print(f"gcs: {f}", file=sys.stderr)
    return 1 if res.hard_failures else 0


def _cmd_report(args: argparse.Namespace) -> int:
    from gcs.report.build import headline_text, report_from_dirs

    groups, md = report_from_dirs(args.runs, args.out, plots=not args.no_plots)
    print(headline_text(groups))
    print(f"report: {md}")
    return 0


def _cmd_fleet(args: argparse.Namespace) -> int:
    import asyncio

    from gcs.profile import fleet_members
    from gcs.runtime.fleet import run_fleet

    profiles = [m for path in args.profiles for m in fleet_members(_load(path, args.tb, args.set))]
    out = args.out if args.out is not None else profiles[0].logging.dir
    try:
        res = asyncio.run(run_fleet(profiles, out, tb_s=args.tb, realtime=args.realtime))
    except ValueError as exc:
        raise UsageError(str(exc)) from None
    s = res.summary
    def sec(v: float | None) -> str:
        return "never" if v is None else f"{v:.2f} s"

    for v in s["vehicles"]:
        print(f"{v['name']}: depth converged at {sec(v['depth_convergence_s'])}, heading at "
              f"{sec(v['yaw_convergence_s'])} after t0 ({v['reason']})")
    print(f"t_b = {s['t_b_s']:g} s; spread: depth {sec(s['depth_convergence_spread_s'])}, heading "
          f"{sec(s['yaw_convergence_spread_s'])}; report in {res.out_dir}")
    return 0 if all(v["reason"] == "mission complete" for v in s["vehicles"]) else 1


def _cmd_tui(args: argparse.Namespace) -> int:
    from gcs.tui.app import run_tui

    if not args.sitl and not args.connect:
        raise UsageError("gcs tui needs --sitl or --connect URL")
    connect = _connect_url(args.connect) if args.connect else None
    return run_tui(connect=connect, sitl=args.sitl, profile_path=args.profile)


def main(argv: list[str] | None = None) -> int:
    """The ``gcs`` command (and ``python -m gcs``): 0 done, 1 the mission failed, 2 bad input."""
    from gcs.link.codec import use_mavlink2

    use_mavlink2()  # process-wide, so set here by the entry point, once, before any pymavlink use
    argv = list(sys.argv[1:] if argv is None else argv)
    if argv[:1] == ["sitl"]:
        # Everything after "sitl" belongs to the simulator's own parser (argparse's
        # REMAINDER would not take options that start with --).
        from sitl.__main__ import main as sitl_main

        return int(sitl_main(argv[1:]) or 0)
    parser = _parser()
    args = parser.parse_args(argv)
    args.argv = argv  # the exact command, for the headers of what sweep and tune write
    if args.cmd != "tui":  # the TUI shows log records in its own pane: stderr would write over the screen
        logging.basicConfig(level=logging.DEBUG if args.debug else logging.WARNING,
                            format="%(levelname)s %(name)s: %(message)s")
    if args.version:
        from gcs import __version__

        print(__version__)
        return 0
    handlers: dict[str, Handler] = {"dry-run": _cmd_dry_run, "run": _cmd_run, "check": _cmd_check,
                                    "preflight": _cmd_preflight, "calibrate-surface": _cmd_calibrate_surface,
                                    "sitl": _cmd_sitl, "tui": _cmd_tui, "compare": _cmd_compare,
                                    "report": _cmd_report, "fleet": _cmd_fleet, "vehicle": vehicle_commands.cmd_vehicle,
                                    "sweep": study_commands.cmd_sweep, "tune": study_commands.cmd_tune,
                                    "pads": pads_command.cmd_pads, "identify": identify_command.cmd_identify}
    if args.cmd is None:
        parser.print_help()
        return 2
    try:
        return handlers[args.cmd](args)
    except (ProfileError, UsageError, ReportError, PilotError, FileNotFoundError, IsADirectoryError,
            PermissionError) as exc:
        if args.debug:
            raise
        msg = str(exc) if not isinstance(exc, OSError) else f"{exc.filename}: {exc.strerror}"
        print(f"gcs: error: {msg}", file=sys.stderr)
        return 2
    except GcsError as exc:  # MissionError, VehicleError, LinkError, SessionError: the flight failed
        if args.debug:
            raise
        print(f"\ngcs: mission failed: {exc}", file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        print("\ngcs: interrupted", file=sys.stderr)
        return 1


if __name__ == "__main__":
    sys.exit(main())
