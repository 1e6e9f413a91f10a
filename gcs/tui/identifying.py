"""The TUI's identification: ``i`` flies the manoeuvre of ``gcs identify`` from where the
vehicle is (:func:`gcs.identify.command.manoeuvre_profile`) as a mission, then fits it and
writes ``plant.yaml`` and ``identify.md`` into its run directory; the fit on the status line.

Between missions only, connected, with a depth and an attitude. The dry mass is the profile's
model's (``sim.vehicle.mass``): the line says so, and ``gcs identify RUN --mass KG`` refits
with the weighed one.
"""

from __future__ import annotations

import asyncio
import math

from gcs.profile import Profile
from gcs.runtime.operator import CommandRefused
from gcs.tui.calibration import CalibrationHost as IdentifyHost  # the same needs of the app
from gcs.tui.calibration import between_missions

__all__ = ["IdentifyHost", "start_identify"]

_NAME = "identify"
#: how many of the manoeuvre's steps to fly (None: all; the tests fly a few)
STEPS: int | None = None


def _fit_lines(run_dir: str, profile: Profile) -> list[str]:
    """Fit the run (in a worker thread: a second of NumPy), write the outputs; the lines to say."""
    from gcs.control.authority import NotExcited
    from gcs.identify.data import load_flight
    from gcs.identify.fit import identify
    from gcs.identify.report import summary_lines, write_outputs

    mass = profile.sim.vehicle.mass * profile.sim.vehicle.inertia_scale
    try:
        res = identify(load_flight(run_dir), mass)
    except NotExcited as exc:
        return [f"identify: {exc}"]
    plant, _ = write_outputs(res, run_dir, profile.sim.vehicle)
    lines = [f"identify {line}" for line in summary_lines(res)]
    lines.append(f"identify: {plant} (dry mass {mass:g} kg from the profile's model: "
                 f"gcs identify {run_dir} --mass KG refits with the weighed one)")
    return lines


def start_identify(app: IdentifyHost) -> str:
    """Start the manoeuvre and its fit in the background; what it is doing, or CommandRefused."""
    from gcs.identify.command import manoeuvre_profile

    op, session = app.operator, app.session
    between_missions(app, _NAME)
    profile = app.profile
    tm = session.vehicle.tm
    src = profile.mission.depth_source
    if tm.attitude is None or src not in tm.depth:
        raise CommandRefused(_NAME, f"no attitude or {src} depth from the vehicle yet")
    depth, heading = tm.depth[src].value, math.degrees(tm.attitude.value.yaw_rad) % 360.0
    try:
        ident = manoeuvre_profile(profile, depth, heading, steps=STEPS)
    except Exception as exc:  # a UsageError (the envelope) or a profile the legs do not fit
        raise CommandRefused(_NAME, str(exc)) from None
    said = op.start(ident)

    async def fit_after() -> None:
        while op.mission_active():
            await asyncio.sleep(0.2)
        res = op.result
        if res is None or res.run_dir is None or res.reason != "mission complete":
            app.say(f"identify: the manoeuvre ended early ({op.end_reason}); nothing fitted")
            return
        try:
            lines = await asyncio.to_thread(_fit_lines, str(res.run_dir), profile)
        except Exception as exc:  # an unreadable run: say so, never lose it in a task
            lines = [f"identify failed: {exc!r}"]
        for line in lines:
            app.say(line)

    asyncio.get_running_loop().create_task(fit_after(), name="tui-identify")
    return f"identify: the manoeuvre from {depth:.2f} m, {heading:.0f}° ({ident.mission.length_text}); {said}"
