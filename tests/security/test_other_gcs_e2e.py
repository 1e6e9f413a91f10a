"""Sysid discipline end to end: a second GCS driving the simulator, and one on our bus."""

from __future__ import annotations

import asyncio
import csv
import json

import pytest
from numpy.testing import assert_allclose

from gcs.link.codec import Codec, mavlink
from gcs.runtime.runner import execute, sim_session

COLS = ["depth_m", "yaw_deg", "pwm1", "pwm2", "pwm3", "pwm4", "pwm5", "pwm6"]


def _run(prof, out, inject=None, echo=False):
    """A dry run; ``inject(sim, link, t)`` is called before every simulator step."""

    async def go():
        session, sim = sim_session(prof)
        link = session.link
        if inject is not None:
            orig = sim.advance

            def advance(dt):
                inject(sim, link, sim.time_s)
                orig(dt)

            sim.advance = advance
        if echo:  # a bus that hands our own frames back to us
            tr = link.transport
            orig_write = tr.write
            tr.write = lambda data: (orig_write(data), link.feed(data))[0]
        res = await execute(prof, session, out)
        return res, session, sim

    return asyncio.run(go())


def _track(run_dir):
    rows = list(csv.DictReader((run_dir / "telemetry.csv").read_text().splitlines()))
    return [[float(r[c]) for c in COLS] for r in rows]


def test_a_gcs_at_sysid_254_cannot_drive_the_simulator(paper_profile, tmp_path):
    """It injects full-down MANUAL_CONTROL at 20 Hz on its own link for the whole mission:
    the flight is the same, number for number, as with nobody else there."""
    prof = paper_profile(mission={"duration_s": 8.0})
    clean, _, _ = _run(prof, tmp_path / "clean")
    state = {"link": None, "next": 0.0}
    intruder = Codec(254, 190)

    def inject(sim, link, t):
        if state["link"] is None:
            state["link"] = sim.add_link()
        if t >= state["next"]:
            state["next"] = t + 0.05
            sim.receive(intruder.encode(mavlink.MAVLink_manual_control_message(1, 1000, 0, 0, 1000, 0)), state["link"])
            sim.read_outgoing(state["link"])

    res, session, sim = _run(prof, tmp_path / "intruded", inject=inject)
    assert clean.reason == res.reason == "mission complete"
    ignored = sim.stats["ignored_foreign"]
    print(f"sysid 254: {ignored} MANUAL_CONTROL ignored by the vehicle; flight unchanged")
    assert ignored > 100
    assert_allclose(_track(res.run_dir), _track(clean.run_dir), rtol=0, atol=1e-9)
    assert not session.link.stats.other_gcs  # on its own link: we never saw it


def test_a_second_vehicle_on_our_link_is_not_listened_to(paper_profile, tmp_path):
    """Another submarine (sysid 2) on the bus streams heartbeats, attitude and pressure that
    disagree wildly with ours: the app listens to sysid 1 only, so the flight is unchanged."""
    prof = paper_profile(mission={"duration_s": 8.0})
    clean, _, _ = _run(prof, tmp_path / "clean")
    other = Codec(2, 1)
    state = {"next": 0.0}

    def inject(sim, link, t):
        if t >= state["next"] and link.vehicle_sysid is not None:
            state["next"] = t + 0.05
            ms = int(t * 1000)
            for msg in (mavlink.MAVLink_heartbeat_message(12, 3, 81, 0, 3, 3),
                        mavlink.MAVLink_attitude_message(ms, 1.0, -1.0, 3.0, 2.0, 2.0, 2.0),
                        mavlink.MAVLink_scaled_pressure2_message(ms, 5000.0, 0.0, 1500, 0)):
                link.feed(other.encode(msg))

    res, session, _sim = _run(prof, tmp_path / "other", inject=inject)
    assert clean.reason == res.reason == "mission complete"
    print(f"sysid 2 on the bus: {session.link.stats.foreign} frames ignored; flight unchanged")
    assert session.link.stats.foreign > 300 and session.link.vehicle_sysid == 1
    assert_allclose(_track(res.run_dir), _track(clean.run_dir), rtol=0, atol=1e-9)


def test_a_second_gcs_on_our_bus_is_detected_and_noted_once(paper_profile, tmp_path):
    """QGroundControl at 255/190 (our own ids) on a shared bus: the vehicle obeys it (same
    sysid as its GCS), so its commands interleave with ours; we notice and say so, once."""
    prof = paper_profile(mission={"duration_s": 6.0})
    qgc = Codec(255, 190)
    state = {"next": 3.0}

    def inject(sim, link, t):
        if t >= state["next"]:
            state["next"] = t + 0.2
            frame = qgc.encode(mavlink.MAVLink_manual_control_message(1, 0, 0, 500, 0, 0))
            sim.receive(frame, link.transport.link_id)  # the vehicle gets it...
            link.feed(frame)  # ...and so do we

    res, session, sim = _run(prof, tmp_path, inject=inject)
    warnings = [n for n in session.notes if "another ground station" in n]
    print(f"second GCS: {warnings}")
    assert warnings == ["warning: another ground station (sysid 255, compid 190) is sending pilot input "
                        "on this link; its commands interleave with ours"]
    assert set(session.link.stats.other_gcs) == {255}
    assert json.loads((res.run_dir / "metrics.json").read_text())["link"]["other_gcs"] == [255]


@pytest.mark.parametrize("name", ["paper-smcft-tb5.yaml", "tuned-smcft-50hz.yaml"])
def test_our_own_frames_echoed_by_the_bus_are_not_another_gcs(paper_profile, tmp_path, name):
    # the 50 Hz profile's sample loop: the bus hands our command back while the step runs in
    # the ATTITUDE's handler, in the middle of the link's decoding of a read
    prof = paper_profile(name, mission={"duration_s": 6.0})
    res, session, _sim = _run(prof, tmp_path, echo=True)
    assert res.reason == "mission complete"
    assert session.link.stats.foreign > 50  # we did hear ourselves
    assert not session.link.stats.other_gcs
    assert not [n for n in session.notes if "another ground station" in n]
