"""``gcs identify``: fit the vehicle's heave and yaw from a run directory or a tlog, or fly the
identification manoeuvre first (``--connect URL`` on a vehicle or SITL, ``--sitl`` on the
embedded simulator) and fit that; writes ``plant.yaml`` and ``identify.md``."""

from __future__ import annotations

import argparse
import asyncio
import math
import sys
from pathlib import Path
from typing import Any

from gcs.errors import UsageError

__all__ = ["add_parser", "cmd_identify", "manoeuvre_profile"]


def add_parser(sub: Any) -> None:
    """The ``identify`` command on ``sub`` (argparse's subparsers)."""
    p = sub.add_parser("identify", help="fit the vehicle's heave and yaw from a dive (or fly the manoeuvre first)")
    p.add_argument("source", nargs="?", default=None, help="a run directory or a .tlog (omit with --connect/--sitl)")
    p.add_argument("--mass", type=float, required=True, metavar="KG", help="the vehicle's dry mass, weighed (kg)")
    p.add_argument("--thrust-scale", type=float, default=None, metavar="S",
                   help="the thrusters against the measured T200 curve, if known (else 1, and the report says so)")
    p.add_argument("--izz", type=float, default=None, metavar="KGM2",
                   help="rigid-body yaw inertia (kg m^2), if known (else the profile's model)")
    p.add_argument("--holdout", default=None, metavar="SOURCE",
                   help="another flight to check the fit on (default: the last 30 %% of this one)")
    p.add_argument("--out", default=None, help="where plant.yaml and identify.md go (default: beside the source)")
    p.add_argument("--connect", default=None, metavar="URL", help="fly the manoeuvre on this vehicle or SITL first")
    p.add_argument("--sitl", action="store_true", help="fly the manoeuvre on the embedded simulator first")
    p.add_argument("--profile", default=None, help="the profile to fly the manoeuvre with (default: the TUI's hold)")
    p.add_argument("--scale", type=float, default=1.0, help="shrink the manoeuvre's steps (0, 1] for a small pool")
    p.add_argument("--set", action="append", default=[], metavar="KEY=VALUE", help="override a profile value")
    p.add_argument("--seed", type=int, default=None, help="the embedded simulator's seed (--sitl)")
    p.add_argument("--skip-preflight", action="store_true", help="(--connect) fly without the pre-dive check")


def _profile(args: argparse.Namespace) -> Any:
    """``--profile`` (default: the TUI's hold) with ``--set``."""
    from gcs.profile import parse_overrides
    from gcs.tui.startup import default_profile

    return default_profile(args.profile, parse_overrides(args.set or []) or None)


def manoeuvre_profile(profile: Any, depth_m: float, heading_deg: float, scale: float = 1.0,
                      steps: int | None = None) -> Any:
    """The profile flying the manoeuvre from (depth, heading): its legs and duration, a fresh
    name; loaded again so every check of a mission runs on it (envelope, t_b, legs)."""
    from gcs.identify.manoeuvre import manoeuvre_legs
    from gcs.profile.yaml_io import parse_profile, profile_to_dict

    s = profile.safety
    try:
        man = manoeuvre_legs(depth_m, heading_deg, s.min_depth_m, s.max_depth_m, scale=scale, steps=steps)
    except ValueError as exc:
        raise UsageError(f"identify: {exc}") from None
    d = profile_to_dict(profile)
    d["name"] = "identify"
    d["mission"]["legs"] = [dict(x) for x in man.legs]
    d["mission"]["duration_s"] = man.duration_s + 2.0
    d["mission"]["disarm_at_end"] = True
    d["trajectory"]["z"] = d["trajectory"]["yaw"] = {"type": "hold"}  # the legs move from a hold
    return parse_profile(d, profile.source)


async def _where_is_it(profile: Any, url: str, opts: Any) -> tuple[float, float]:
    """A live vehicle's depth (m) and heading (deg) before the manoeuvre, changing nothing."""
    from gcs.runtime.runner import live_session

    session = live_session(profile, url, opts)
    try:
        await session.open()
        v = session.vehicle
        await v.wait_heartbeat(profile.connection.heartbeat_timeout_s)
        src = profile.mission.depth_source
        if not await v.until(lambda: v.tm.attitude is not None and src in v.tm.depth, 10.0):
            raise UsageError(f"identify: no attitude and {src} depth from the vehicle in 10 s")
        assert v.tm.attitude is not None
        return float(v.tm.depth[src].value), math.degrees(v.tm.attitude.value.yaw_rad) % 360.0
    finally:
        await session.close(disarm=False)


def _fly(args: argparse.Namespace, profile: Any) -> Path:
    """Fly the manoeuvre from ``profile`` (live or embedded); the run directory."""
    from gcs.runtime.runner import LinkOptions, dry_run, run_live, run_summary

    if args.sitl:
        ident = manoeuvre_profile(profile, profile.sim.initial_depth_m, math.degrees(profile.sim.initial_yaw_rad),
                                args.scale)
        res = dry_run(ident, out_dir=args.out or profile.logging.dir, seed=args.seed)
    else:
        from gcs.link.endpoint import parse_endpoint

        url = args.connect
        try:
            parse_endpoint(url)
        except ValueError as exc:
            raise UsageError(f"--connect: {exc}") from None
        depth, heading = asyncio.run(_where_is_it(profile, url, LinkOptions()))
        ident = manoeuvre_profile(profile, depth, heading, args.scale)
        print(f"identify: from {depth:.2f} m, heading {heading:.0f}°: {len(ident.mission.legs)} legs, "
              f"{ident.mission.duration_s:.0f} s", file=sys.stderr)
        res = run_live(ident, url, out_dir=args.out or profile.logging.dir, preflight=not args.skip_preflight)
    print(run_summary(res))
    if res.run_dir is None:
        raise UsageError("identify: the manoeuvre wrote no run directory (logging off?)")
    if res.reason not in ("mission complete",):
        raise UsageError(f"identify: the manoeuvre ended early ({res.reason}); nothing fitted")
    return res.run_dir


def cmd_identify(args: argparse.Namespace) -> int:
    from gcs.control.authority import NotExcited
    from gcs.identify.data import load_flight
    from gcs.identify.fit import identify
    from gcs.identify.report import summary_lines, write_outputs

    flying = args.sitl or args.connect is not None
    if flying == (args.source is not None) or (args.sitl and args.connect):
        raise UsageError("identify: give a run directory or tlog, or one of --connect URL / --sitl (to fly first)")
    if not 0.0 < args.scale <= 1.0:
        raise UsageError(f"--scale: expected a number in (0, 1], got {args.scale:g}")
    profile = _profile(args)  # flies the manoeuvre, and its model is what the overlay keeps
    source = _fly(args, profile) if flying else Path(args.source)
    try:
        data = load_flight(source)
        held = load_flight(args.holdout) if args.holdout else None
        res = identify(data, args.mass, thrust_scale=args.thrust_scale, izz_kg_m2=args.izz, heldout=held)
    except NotExcited as exc:
        print(f"identify: {exc}")
        return 1
    except ValueError as exc:
        raise UsageError(f"identify: {exc}") from None
    out = Path(args.out) if args.out and not flying else (source if source.is_dir() else
                                                          source.with_name(source.stem + "-identify"))
    plant, md = write_outputs(res, out, profile.sim.vehicle)  # what was not identified stays the model's
    for line in summary_lines(res):
        print(line)
    print(f"wrote {plant} and {md}")
    return 1 if res.problems else 0
