"""The vehicle facade waits on futures its messages resolve (issue 23 item 3), not by polling."""

from __future__ import annotations

import ast
import asyncio
from pathlib import Path

from gcs.link.codec import mavlink
from gcs.runtime.runner import sim_session

ROOT = Path(__file__).resolve().parents[2]


def test_a_wait_ends_at_the_message_that_answers_it(paper_profile):
    prof = paper_profile("tuned-smcft-50hz.yaml", sim={"boot_elapsed_s": 30.0})

    async def go():
        session, _ = sim_session(prof)
        v = session.vehicle
        await session.open()
        try:
            await v.wait_heartbeat(5.0)
            assert v.tm.heartbeat is not None and v.tm.heartbeat.t_rx == session.clock.now()  # at once
            got: list[float] = []
            acked = []
            unsubscribe = v.link.subscribe(lambda msg, t: acked.append(t) if msg.get_type() == "COMMAND_ACK" else None)
            res = await v.command(mavlink.MAV_CMD_SET_MESSAGE_INTERVAL, mavlink.MAVLINK_MSG_ID_ATTITUDE, 20000)
            got.append(session.clock.now())
            unsubscribe()
            assert res == mavlink.MAV_RESULT_ACCEPTED and acked and got[0] == acked[0]  # the ACK's own instant
            t0 = session.clock.now()
            assert await v.until(lambda: False, 0.3) is False  # the time is up: no earlier, no later
            assert abs(session.clock.now() - t0 - 0.3) < 1e-9
            assert v._waits == []  # nothing left behind
        finally:
            await session.close(disarm=False)

    asyncio.run(go())


def test_the_vehicle_facade_has_no_polling_loop():
    tree = ast.parse((ROOT / "gcs/vehicle.py").read_text(encoding="utf-8"))
    polls = [node.lineno for node in ast.walk(tree) if isinstance(node, ast.While)
             for inner in ast.walk(node) if isinstance(inner, ast.Await)
             and "sleep" in ast.unparse(inner) and "0.5" not in ast.unparse(inner)]
    assert polls == [], f"a while loop sleeping to poll at lines {polls} (the arm retry's 0.5 s pacing is not one)"


def test_two_tasks_sending_one_command_at_once_both_return_on_its_ack(paper_profile):
    """An ABORT's disarm and the mission's own shutdown disarm run together: the ACK that
    answers one answers both (the second used to find it taken and raise KeyError)."""
    prof = paper_profile("tuned-smcft-50hz.yaml", sim={"boot_elapsed_s": 30.0})

    async def go():
        session, sim = sim_session(prof)
        v = session.vehicle
        await session.open()
        try:
            await v.wait_heartbeat(5.0)
            await v.arm()
            t0 = session.clock.now()
            await asyncio.gather(v.disarm(), v.disarm())
            assert sim.armed is False
            assert session.clock.now() - t0 < 0.5  # on the first ACK, not a resend a second later
        finally:
            await session.close(disarm=False)

    asyncio.run(go())
