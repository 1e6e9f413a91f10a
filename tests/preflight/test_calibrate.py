"""A boot at depth, the pre-dive check's calibration reason, and ``gcs calibrate-surface``.

In-process (lock step, real MAVLink bytes): a vehicle powered on at 0.3 m reads 0 there
(ArduSub's boot-time ground pressure, sitl/ardusub/barometer.py); it floats up within its
first 10 s, re-zeroing on the way without announcing it, so the station that read
BARO2_GND_PRESS at connect reads ~-0.2 m at the surface: the check fails with the
calibration reason, calibrate-surface fixes it (and saves it on the vehicle). Then the same
against ``python -m sitl`` through the command line.
"""

from __future__ import annotations

import asyncio
import json
import subprocess
import sys

from gcs.calibrate import STEADY_STD_M, calibrate_surface
from gcs.preflight import preflight
from gcs.preflight.checks import Observation
from gcs.preflight.settings import ABOVE_SURFACE_M, envelope, start_depth
from gcs.runtime.runner import sim_session
from gcs.samples import Sample
from tests.standalone import standalone_sitl

from .conftest import ROOT, tuned

#: powered on at 0.3 m, just now: the station connects at power-on
BOOT_AT_DEPTH = {"sim__boot_depth_m": 0.3, "sim__initial_depth_m": 0.3, "sim__boot_elapsed_s": 0.0}


def _obs(depth_m: float) -> Observation:
    obs = Observation(link="tcp:127.0.0.1:5760", our_sysid=255, heard_vehicle=True)
    obs.tm.depth["scaled_pressure2"] = Sample(depth_m, 30.0, 30.0)
    return obs


def test_a_depth_above_the_surface_beyond_the_noise_names_the_calibration():
    prof = tuned()
    c = start_depth(_obs(-0.3), prof)
    assert c.level == "fail"
    assert "calibrated 0.30 m below it (a boot or reboot at depth)" in c.seen
    assert "gcs calibrate-surface --connect tcp:127.0.0.1:5760" in c.action and "disarmed" in c.action
    e = envelope(_obs(-0.3), tuned(safety__min_depth_m=-0.1))
    assert e.level == "fail" and "calibrated below the surface" in e.seen and "calibrate-surface" in e.action
    within = start_depth(_obs(-(ABOVE_SURFACE_M - 0.01)), prof)  # noise, not a calibration
    assert "calibrated" not in within.seen and within.level == "ok"


def test_a_boot_at_depth_fails_the_check_and_calibrate_surface_fixes_it():
    prof = tuned(**BOOT_AT_DEPTH)

    async def go():
        session, sim = sim_session(prof)
        try:
            _, checks = await preflight(session, prof)
            first = [c for c in checks if c.name == "start depth"][0]
            await session.clock.sleep(15.0)  # floated up and settled at the surface
            stale = session.vehicle.depth("scaled_pressure2").value
            cal = await calibrate_surface(session, prof)
            fixed = session.vehicle.depth("scaled_pressure2").value
            _, again = await preflight(session, prof)
            return first, stale, cal, fixed, [c for c in again if c.name == "start depth"][0], sim
        finally:
            await session.close(disarm=False)

    first, stale, cal, fixed, again, sim = asyncio.run(go())
    assert first.level == "fail" and "calibrated" in first.seen and "calibrate-surface" in first.action, first
    assert stale < -0.1, "the station's depth should be stale at the surface (no announcement in the first 10 s)"
    assert cal.ok, cal.reason
    assert cal.result == "ACCEPTED" and cal.ground_before_pa > cal.ground_after_pa + 0.1 * 9800.0
    assert cal.depth_before_m < -0.1 and abs(cal.depth_after_m) < 0.02
    assert "BARO2_GND_PRESS" in cal.line() and "saved on the vehicle" in cal.line()
    assert abs(fixed) < 0.02
    assert again.level == "ok" and "calibrated" not in again.seen
    assert sim.baro_saved_pa == cal.ground_after_pa  # kept across a reboot


def test_calibrate_surface_refuses_an_armed_or_moving_vehicle():
    async def armed():
        prof = tuned()
        session, sim = sim_session(prof)
        try:
            await session.connect()
            await session.arm()
            return await calibrate_surface(session, prof), sim
        finally:
            await session.close()

    cal, sim = asyncio.run(armed())
    assert not cal.ok and cal.result is None and "armed" in cal.reason and "Disarm to allow calibration" in cal.reason
    assert sim.baro_saved_pa is None  # nothing was sent

    async def moving():
        prof = tuned(sim__boot_depth_m=0.9, sim__initial_depth_m=0.9)  # floats up from 0.9 m
        session, sim = sim_session(prof)
        try:
            return await calibrate_surface(session, prof), sim
        finally:
            await session.close(disarm=False)

    cal, sim = asyncio.run(moving())
    assert not cal.ok and "not steady" in cal.reason and cal.depth_std_m >= STEADY_STD_M
    assert sim.baro_saved_pa is None


def _gcs(*args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, "-m", "gcs", *args], capture_output=True, text=True, timeout=120,
                          cwd=ROOT)


def test_calibrate_surface_against_python_m_sitl():
    with standalone_sitl("--booted") as url:
        r = _gcs("calibrate-surface", "--connect", url)
        assert r.returncode == 0, r.stdout + r.stderr
        assert r.stdout.startswith("calibrated at the surface: BARO2_GND_PRESS ") and " -> " in r.stdout
        j = _gcs("calibrate-surface", "--connect", url, "--json")
        assert j.returncode == 0, j.stderr
        out = json.loads(j.stdout)
        assert out["ok"] is True and out["result"] == "ACCEPTED" and abs(out["depth_after_m"]) < 0.02
    with standalone_sitl("--booted", "--boot-depth", "1", "--initial-depth", "1") as url:  # floating up
        r = _gcs("calibrate-surface", "--connect", url)
        assert r.returncode == 1 and r.stderr.strip().startswith("calibrate-surface refused: the depth is not steady")
        assert len(r.stderr.strip().splitlines()) == 1, r.stderr
    r = _gcs("calibrate-surface", "--connect", "tcp:nowhere")
    assert r.returncode == 2 and "Traceback" not in r.stderr
    r = _gcs("calibrate-surface", "--connect", "tcp:127.0.0.1:1")  # nobody there
    assert r.returncode == 1 and r.stderr.startswith("calibrate-surface failed: ") and len(r.stderr.splitlines()) == 1


def test_the_station_follows_the_ground_pressure_the_vehicle_announces():
    """Another station (QGC) calibrates while our reads are lost: the announcement alone
    moves our depth to ~0, and a lost re-read leaves the last ground pressure standing."""
    from gcs.link.codec import Codec, mavlink

    from .conftest import drop_tx

    prof = tuned(**BOOT_AT_DEPTH)

    async def go():
        session, sim = sim_session(prof)
        try:
            await session.connect()
            v = session.vehicle
            drop_tx(lambda m: m.get_type() == "PARAM_REQUEST_READ")(sim, session)
            await v.wait_heartbeat(1.0)
            while v.depth("scaled_pressure2") is None:  # the streams start 1.75 s after power-on
                await session.clock.sleep(0.1)
            assert await v.read_param("BARO2_GND_PRESS", timeout_s=0.2, retries=0) is None  # lost, at depth
            await session.clock.sleep(15.0)  # floated up: re-zeroed in its first 10 s, not announced
            stale = v.depth("scaled_pressure2").value
            qgc = Codec(250, 190)
            sim.receive(qgc.encode(mavlink.MAVLink_command_long_message(
                1, 1, mavlink.MAV_CMD_PREFLIGHT_CALIBRATION, 0, 0, 0, 1, 0, 0, 0, 0)), session.link.transport.link_id)
            await session.clock.sleep(2.5)
            followed = v.depth("scaled_pressure2").value
            lost = await v.read_param("BARO2_GND_PRESS", timeout_s=0.2, retries=0)  # dropped: no answer
            await session.clock.sleep(0.3)
            return stale, followed, lost, v.depth("scaled_pressure2").value, sim
        finally:
            await session.close(disarm=False)

    stale, followed, lost, after_lost_read, sim = asyncio.run(go())
    assert stale < -0.1
    assert sim.baro_saved_pa is not None and abs(followed) < 0.02
    assert lost is None and abs(after_lost_read) < 0.02  # not a sample from the first lost read, at depth
