"""The pre-dive check against the in-process simulator in lock step (real MAVLink bytes).

``check(profile, ...)`` runs :func:`gcs.preflight.preflight` on a fresh simulator built
from ``sim_profile`` (default: the profile itself); ``prepare(sim, session)`` injects a
condition into the simulated vehicle before the check, ``during`` adds stations that run
meanwhile on the session clock. Levels are asserted line by line.
"""

from __future__ import annotations

import asyncio
from collections.abc import Awaitable, Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import pytest
from pymavlink.dialects.v20 import ardupilotmega as mav2

from gcs.link.codec import mavlink
from gcs.preflight import Check, Observation, preflight
from gcs.profile import Profile, load_profile
from gcs.runtime.runner import LinkOptions, sim_session

ROOT = Path(__file__).resolve().parents[2]
PROFILES = ROOT / "profiles"
TUNED = PROFILES / "tuned-smcft-50hz.yaml"
#: the simulated vehicle has finished its boot (sitl.ardusub.boot.BOOTED_S is 30 s)
BOOTED = {"sim.boot_elapsed_s": 30.0}


def tuned(**overrides: Any) -> Profile:
    """The tuned profile on a booted vehicle, with ``overrides`` (dotted keys)."""
    return load_profile(TUNED, overrides={**BOOTED, **{k.replace("__", "."): v for k, v in overrides.items()}})


@dataclass
class Result:
    obs: Observation
    checks: list[Check]
    sim: Any
    link_id: int
    notes: list[str] = field(default_factory=list)

    def line(self, name: str) -> Check:
        found = [c for c in self.checks if c.name == name]
        assert found, f"no check {name!r} in {[c.name for c in self.checks]}"
        return found[0]

    def levels(self) -> dict[str, str]:
        return {c.name: c.level for c in self.checks}


Prepare = Callable[[Any, Any], None]
During = Callable[[Any, Any], Awaitable[None]]


async def check_async(profile: Profile, *, sim_profile: Profile | None = None, prepare: Prepare | None = None,
                      during: tuple[During, ...] = (), opts: LinkOptions | None = None) -> Result:
    session, sim = sim_session(sim_profile or profile, opts=opts)
    if prepare is not None:
        prepare(sim, session)
    tasks = [asyncio.ensure_future(d(sim, session)) for d in during]
    try:
        obs, checks = await asyncio.wait_for(preflight(session, profile), 30.0)
    finally:
        for t in tasks:
            t.cancel()
        await session.link.close()
    return Result(obs, checks, sim, session.link.transport.link_id)


def check(profile: Profile, **kw: Any) -> Result:
    return asyncio.run(check_async(profile, **kw))


class Station:
    """Another ground station on the vehicle's link (as MAVProxy routes one): a pymavlink
    MAVLink 2 encoder with its own sysid/compid whose frames reach the vehicle on our link
    and reach us too. It sends its HEARTBEAT and REQUEST_DATA_STREAM (all streams at
    ``rate_hz``) every ``period_s`` of the session clock."""

    def __init__(self, sysid: int = 250, compid: int = 190, rate_hz: int = 4, period_s: float = 0.25,
                 mav_type: int = mavlink.MAV_TYPE_GCS, request_streams: bool = True, pilot: bool = False) -> None:
        self.mav = mav2.MAVLink(None, srcSystem=sysid, srcComponent=compid)
        self.rate_hz, self.period_s, self.mav_type = rate_hz, period_s, mav_type
        self.request_streams = request_streams
        self.pilot = pilot  #: also MANUAL_CONTROL, neutral sticks (QGroundControl with its joystick on)
        self.sent = 0

    async def __call__(self, sim: Any, session: Any) -> None:
        link_id = session.link.transport.link_id
        while True:
            msgs = [mav2.MAVLink_heartbeat_message(self.mav_type, mavlink.MAV_AUTOPILOT_INVALID, 0, 0, 4, 3)]
            if self.request_streams:
                msgs.append(mav2.MAVLink_request_data_stream_message(1, 1, mavlink.MAV_DATA_STREAM_ALL,
                                                                     self.rate_hz, 1))
            if self.pilot:
                msgs.append(mav2.MAVLink_manual_control_message(1, 0, 0, 500, 0, 0))
            for m in msgs:
                frame = bytes(m.pack(self.mav))
                sim.receive(frame, link_id)
                session.link.feed(frame)
                self.sent += 1
            await session.clock.sleep(self.period_s)


def set_param(name: str, value: float) -> Prepare:
    """Set a parameter on the simulated vehicle before the check (as its owner would)."""
    def prepare(sim: Any, session: Any) -> None:
        assert sim.params.set(name, value)
    return prepare


def drop_tx(pred: Callable[[Any], bool]) -> Prepare:
    """Drop what we send when ``pred(message)`` holds (the link loses those frames)."""
    def prepare(sim: Any, session: Any) -> None:
        dec = mav2.MAVLink(None)
        dec.robust_parsing = True

        def tx_filter(data: bytes) -> bytes:
            msgs = dec.parse_buffer(data) or []
            return b"" if any(pred(m) for m in msgs) else data
        session.link.transport.tx_filter = tx_filter
    return prepare


@pytest.fixture
def booted() -> Profile:
    return tuned()
