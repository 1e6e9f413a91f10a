"""The TUI's surface calibration: ``c`` in the checklist runs ``gcs calibrate-surface`` on the
session the TUI holds (:func:`gcs.calibrate.calibrate_surface`), then the checks again.

Only when connected, disarmed and between missions, and not while the checks run (both
talk to the vehicle). The result is one line on the status line (what changed, or why not).
"""

from __future__ import annotations

import asyncio
import weakref
from typing import Protocol

from gcs.calibrate import calibrate_surface
from gcs.profile import Profile
from gcs.runtime.operator import CommandRefused, Operator
from gcs.runtime.session import Session

__all__ = ["CalibrationHost", "between_missions", "start_calibration"]

_NAME = "calibrate"


class CalibrationHost(Protocol):
    """What the calibration needs of the app (:class:`gcs.tui.app.GcsApp` has it)."""

    session: Session
    operator: Operator

    @property
    def profile(self) -> Profile: ...
    def say(self, text: str) -> None: ...


#: one calibration per session at a time
_running: weakref.WeakKeyDictionary[Session, asyncio.Task[None]] = weakref.WeakKeyDictionary()


def between_missions(app: CalibrationHost, name: str) -> None:
    """Refuse ``name`` (CommandRefused) unless connected and no mission is running: what a
    command that talks to the vehicle on its own needs (this calibration, the identification)."""
    if not app.session.connected:
        raise CommandRefused(name, "not connected yet")
    if app.operator.mission_active():
        raise CommandRefused(name, "a mission is running")


def start_calibration(app: CalibrationHost) -> str:
    """Start the calibration in the background; what it is doing, or CommandRefused."""
    op, session = app.operator, app.session
    between_missions(app, _NAME)
    if op.armed_or_flying():
        raise CommandRefused(_NAME, "the vehicle is armed: disarm it first (z); ArduSub refuses to calibrate armed")
    if op.preflight_running():
        raise CommandRefused(_NAME, "the checks are running: try again when they are done")
    task = _running.get(session)
    if task is not None and not task.done():
        raise CommandRefused(_NAME, "already calibrating")
    profile = app.profile

    async def run() -> None:
        try:
            cal = await calibrate_surface(session, profile)
        except Exception as exc:  # the link failed: say so, never lose it in a task
            app.say(f"calibrate-surface failed: {exc}")
            return
        app.say(cal.line())
        if cal.ok:
            try:
                op.rerun_preflight(profile)  # the start-depth line follows the new zero
            except CommandRefused as err:
                app.say(str(err))

    _running[session] = asyncio.get_running_loop().create_task(run(), name="tui-calibrate")
    return "calibrating at the surface: 2 s of steady depth, then ArduSub's barometer calibration (~1.6 s)"
