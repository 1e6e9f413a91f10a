"""Fixtures for the TUI tests: the app on the in-process simulator in LOCK STEP.

Simulated time advances whenever the mission loop (or our heartbeat) sleeps on the
session clock, so tens of mission seconds pass in about a second of wall time. Waits poll
app state with a wall-clock guard; nothing asserts on wall time.
"""

import asyncio
from pathlib import Path

import pytest

from tests import waiting

ROOT = Path(__file__).resolve().parents[2]
PROFILES = ROOT / "profiles"
TUNED = PROFILES / "tuned-smcft-50hz.yaml"


@pytest.fixture
def tuned_profile(tmp_path):
    """The tuned 50 Hz SMC-FT, 20 s long, logging under tmp_path."""
    from gcs.profile import load_profile

    return load_profile(TUNED, overrides={"mission.duration_s": 20.0, "logging.dir": str(tmp_path / "runs")})


@pytest.fixture
def make_app():
    """``make_app(profile) -> GcsApp`` flying a lock-step simulator (``app.simulator``)."""
    from gcs.runtime.runner import sim_session
    from gcs.tui.app import GcsApp

    def make(profile):
        return GcsApp(profile, lambda p: sim_session(p, realtime=False))

    return make


async def until(pilot, cond, what: str, wall_s: float = 20.0) -> None:
    """Let the app (and the lock-step simulator) run until ``cond()``; fail after ``wall_s``."""
    await waiting.until(cond, what, wall_s)


async def mission_at(pilot, app, t_s: float) -> None:
    """Wait until the app's mission has flown ``t_s`` seconds of mission time."""
    await until(pilot, lambda: app.mission is not None and app.mission.snapshot.t_s >= t_s, f"t = {t_s:g} s")


async def sim_time_passes(pilot, app, dt_s: float) -> None:
    """Wait until ``dt_s`` seconds of simulated time have passed on the session clock."""
    t_end = app.session.clock.now() + dt_s
    await until(pilot, lambda: app.session.clock.now() >= t_end, f"{dt_s:g} s of simulated time")


async def connected(pilot, app) -> None:
    await until(pilot, lambda: app.session.connected, "the vehicle to connect")


async def checked(pilot, app) -> None:
    """Connected, and the first pre-dive checks done."""
    await connected(pilot, app)
    await until(pilot, lambda: not app.operator.preflight_running() and app.operator.preflight_obs is not None,
                "the first checks")


async def fly_to(pilot, app, t_s: float, *, arm_first: bool = False) -> None:
    """Connect, arm with ``a`` first if asked (else ``s`` arms), start with ``s``, and wait
    until the mission has flown ``t_s`` s: the start most tests of a flying app share."""
    await connected(pilot, app)
    if arm_first:
        await press(app, "a")
        await until(pilot, lambda: app.simulator.armed, "the simulator to arm")
    await press(app, "s")
    await mission_at(pilot, app, t_s)


def _key_event(key: str):
    from textual import events
    from textual.keys import _character_to_key

    if len(key) == 1:
        return events.Key(key if key.isalnum() else _character_to_key(key), key)
    return events.Key(key, None)


async def press(app, *keys: str) -> None:
    """Keys as the terminal driver would deliver them, without Pilot's wait for an idle CPU.

    ``pilot.press`` waits for the event loop to go idle, which never happens while the
    lock-step simulator free-runs (our heartbeat sleeps on its clock): each press would
    cost a second of wall time and minutes of simulated time. Callers then wait for the
    key's effect with :func:`until`.
    """
    for key in keys:
        app.post_message(_key_event(key))
        await asyncio.sleep(0.005)
    await asyncio.sleep(0.02)


INPUTS = {"b": "tb", "g": "set", "p": "profile", "t": "target"}


async def type_into(app, key: str, text: str) -> None:
    """Focus an input with its key (b, g, p) and type ``text`` over the selection, no Enter."""
    inp = app.query_one(f"#{INPUTS[key]}")
    await press(app, key)
    await until(None, lambda: app.focused is inp, f"the {INPUTS[key]} input to take focus")
    await press(app, *list(text))
    await until(None, lambda: inp.value == text, f"{text!r} typed into {INPUTS[key]}")


async def submit(app, key: str, text: str) -> None:
    """Type ``text`` into an input and press Enter; returns once the keys are back to commands."""
    await type_into(app, key, text)
    await press(app, "enter")
    await until(None, lambda: app.focused is None, "Enter to hand the keys back")
