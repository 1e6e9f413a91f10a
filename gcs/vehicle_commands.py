"""``gcs vehicle list|forget|fit``: what earlier runs measured of each vehicle (:mod:`gcs.measured`)."""

from __future__ import annotations

import argparse
from typing import Any

from gcs.errors import UsageError

__all__ = ["add_parser", "cmd_vehicle"]


def add_parser(sub: Any) -> None:
    """The ``vehicle`` command and its three actions on ``sub`` (argparse's subparsers)."""
    vh = sub.add_parser("vehicle", help="what earlier runs measured of each vehicle (the heading's authority)")
    vsub = vh.add_subparsers(dest="vehicle_cmd", required=True)
    vsub.add_parser("list", help="every vehicle measured, with its fit and the run it came from")
    vf = vsub.add_parser("forget", help="drop a vehicle's measurement (the next check uses the nominal plant)")
    vf.add_argument("key", help="the vehicle as gcs vehicle list names it (uid-... or sysid-N)")
    vr = vsub.add_parser("fit", help="fit the heading's authority from a run directory (keeps nothing)")
    vr.add_argument("run_dir")


def cmd_vehicle(args: argparse.Namespace) -> int:
    from gcs import measured
    from gcs.control.authority import NotExcited

    if args.vehicle_cmd == "forget":
        if not measured.forget(args.key):
            raise UsageError(f"nothing measured for {args.key} (gcs vehicle list names the vehicles)")
        print(f"{args.key}: measurement dropped")
        return 0
    if args.vehicle_cmd == "fit":
        try:
            print(f"heading: {measured.fit_run(args.run_dir).describe()}")
        except NotExcited as exc:
            print(str(exc))
            return 1
        return 0
    keys = measured.keys()
    if not keys:
        print(f"no vehicle measured yet ({measured.state_dir()})")
    for key in keys:
        axes, problem = measured.load(key)
        if problem:
            print(f"{key}: {problem}")
        for axis, m in sorted(axes.items()):
            print(f"{key} {axis}: {m.fit.describe()}; {m.source()}")
    return 0
