"""Clocks: the one place the runtime reads time.

The control loop, the vehicle facade and the supervisor never call ``time`` themselves; they
ask a clock. :class:`WallClock` is real time (asyncio's monotonic clock) for a vehicle or a
SITL over the network; the dry-run clock (``gcs.dryrun.SimClock``) advances the in-process
simulator in lock step, so a 60 s mission runs in about a second with the same code.
"""

from __future__ import annotations

import asyncio
import time
from typing import Protocol


class Clock(Protocol):
    def now(self) -> float:
        """Seconds on this clock's monotonic time base."""

    async def sleep_until(self, t: float) -> None:
        """Return once ``now() >= t`` (at once if it already is)."""

    async def sleep(self, dt: float) -> None:
        """Let ``dt`` seconds pass."""

    def wall_epoch_s(self) -> float:
        """Unix time (s) corresponding to ``now() == 0``, for tlog timestamps."""

    def wake(self) -> None:
        """A task became runnable outside a clock sleep (a callback resolved its future): a
        lock-step clock lets it run before time moves on; real clocks need nothing."""


class WallClock:
    """Real time. ``now()`` is ``time.monotonic()`` minus the construction instant."""

    def __init__(self) -> None:
        self._t0 = time.monotonic()
        self._epoch = time.time()

    def now(self) -> float:
        return time.monotonic() - self._t0

    async def sleep_until(self, t: float) -> None:
        delay = t - self.now()
        if delay > 0:
            await asyncio.sleep(delay)
        else:
            await asyncio.sleep(0)  # still yield, so readers and the TUI get the loop

    async def sleep(self, dt: float) -> None:
        await self.sleep_until(self.now() + dt)

    def wall_epoch_s(self) -> float:
        return self._epoch

    def wake(self) -> None:
        pass  # the event loop runs woken tasks as soon as the callback returns
