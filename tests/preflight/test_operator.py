"""The operator's start rule (gcs.runtime.operator): blocked while the preflight runs or a
check fails for the profile being started, re-checked against that profile without a new
connection. On the lock-step simulator, no UI."""


import pytest

from gcs.runtime.operator import CommandRefused, Operator
from gcs.runtime.runner import sim_session
from tests.waiting import until

from .conftest import tuned


async def test_start_waits_for_the_checks_and_refuses_a_failing_one(tmp_path):
    bad = tuned(mission__depth_source="local_position_ned", estimator__depth="differentiator",
                logging__dir=str(tmp_path))
    session, sim = sim_session(bad)
    op = Operator(session)
    try:
        assert op.connect(5.0, bad).startswith("connecting: preflight")
        await until(op.preflight_running, "the preflight to start")
        with pytest.raises(CommandRefused, match="still running"):
            op.start(bad)
        await until(lambda: session.connected, "the connect after the preflight")
        with pytest.raises(CommandRefused, match=r"start refused: preflight: signal LOCAL_POSITION_NED: no "):
            op.start(bad)
        assert op.mission is None and not sim.armed
        # the same observation, another profile: the fix needs no new connection
        good = tuned(logging__dir=str(tmp_path), mission__duration_s=6.0)
        assert all(c.level == "ok" for c in op.checks_for(good))
        op.start(good)
        await until(lambda: op.mission is not None, "the mission")
        with pytest.raises(CommandRefused, match="a mission is running"):
            op.rerun_preflight(good)
    finally:
        await op.shutdown("test over")
    assert not sim.armed
