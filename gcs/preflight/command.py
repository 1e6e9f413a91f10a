"""``gcs preflight``: the checklist on the terminal (one line per check) or as JSON.

Exit status: 0 when nothing fails, 1 when a check fails (bad arguments are 2, from the
``gcs`` entry point). ``--connect sitl`` (or a profile whose ``connection.url`` is
``sitl``) checks the in-process simulator in lock step.
"""

from __future__ import annotations

import asyncio
import json
import sys
import time
from typing import TextIO

from gcs.preflight import Check, Observation, as_json, failures, preflight, summary
from gcs.profile import Profile
from gcs.runtime.runner import LinkOptions, live_session, sim_session

__all__ = ["main", "check_once"]


async def check_once(profile: Profile, url: str, opts: LinkOptions | None = None) -> tuple[Observation, list[Check]]:
    """Open a session on ``url`` (``sitl``: the in-process simulator), check, close the link.

    Nothing was commanded, so closing is closing the link: no neutral, no disarm is sent.
    """
    if url == "sitl":
        session, _ = sim_session(profile, opts=opts)
    else:
        session = live_session(profile, url, opts)
    try:
        return await preflight(session, profile)
    finally:
        await session.link.close()


def main(profile: Profile, url: str, opts: LinkOptions | None = None, *, as_json_output: bool = False,
         out: TextIO | None = None) -> int:
    """Run the check and print it; the exit status (0 nothing fails, 1 something does)."""
    out = out or sys.stdout
    t0 = time.perf_counter()
    obs, checks = asyncio.run(check_once(profile, url, opts))
    wall_s = time.perf_counter() - t0
    if as_json_output:
        print(json.dumps(as_json(obs, checks, wall_s), indent=2), file=out)
    else:
        for c in checks:
            print(c.line(), file=out)
        print(f"preflight of {profile.name} on {obs.link}: {summary(checks)} ({wall_s:.1f} s)", file=out)
    return 1 if failures(checks) else 0
