"""Waiting in async tests for a condition that the app or the lock-step simulator makes true."""

from __future__ import annotations

import asyncio
import time
from collections.abc import Callable

import pytest


async def until(cond: Callable[[], object], what: str, wall_s: float = 20.0) -> None:
    """Yield to the event loop until ``cond()``; fail the test after ``wall_s`` (wall s).

    Not Textual's ``pilot.pause()``: it waits for an idle screen, and the lock-step simulator keeps
    the loop busy, so mission time would run far past the point waited for.
    """
    t0 = time.monotonic()
    while not cond():
        if time.monotonic() - t0 > wall_s:
            pytest.fail(f"timed out after {wall_s:g} s (wall) waiting for {what}")
        await asyncio.sleep(0.002)
