"""Conformance: the boot as ArduSub 4.7 does it (times measured in the firmware tlogs, see
:mod:`sitl.ardusub.boot`): STATUSTEXTs and their order, streams from "ArduPilot Ready",
EKF_STATUS_REPORT flags, SYS_STATUS health, the heading jumps, and a vehicle already booted."""

from __future__ import annotations

import math

import numpy as np
import pytest

from gcs.link.codec import mavlink
from sitl.angles import wrap_pi
from sitl.ardusub import boot

EKF = mavlink.MAVLINK_MSG_ID_EKF_STATUS_REPORT
ATT = mavlink.MAVLINK_MSG_ID_ATTITUDE


def _timed(v, g, seconds, dt=0.01, each=None):
    """[(vehicle time, message)] over ``seconds``."""
    out = []
    for _ in range(int(round(seconds / dt))):
        if each is not None:
            each()
        v.advance(dt)
        out += [(v.time_s, m) for m in g.poll()]
    return out


def _texts(timed):
    return [(t, m.text) for t, m in timed if m.get_type() == "STATUSTEXT"]


def test_statustexts_in_the_firmwares_order_and_times(fresh):
    v, g = fresh
    texts = _texts(_timed(v, g, 8.0))
    expected = [
        (0.15, "Calibrating barometer"), (1.75, "Barometer 1 calibration complete"),
        (1.75, "Barometer 2 calibration complete"), (1.75, "ArduPilot Ready"), (1.75, "AHRS: DCM active"),
        (3.755, "EKF3 IMU0 initialised"), (3.755, "EKF3 IMU1 initialised"), (3.755, "AHRS: EKF3 active"),
        (5.28, "EKF3 IMU0 tilt alignment complete"), (5.28, "EKF3 IMU1 tilt alignment complete"),
        (5.36, "EKF3 IMU0 MAG0 initial yaw alignment complete"),
        (5.36, "EKF3 IMU1 MAG0 initial yaw alignment complete"),
    ]
    assert [x for _, x in texts] == [x for _, x in expected]  # never armed: no in-flight alignment
    for (t, _), (t_exp, _) in zip(texts, expected, strict=True):
        assert t_exp <= t < t_exp + 0.0101  # the tick after it fell due


def test_streams_start_at_ardupilot_ready(fresh):
    v, g = fresh
    timed = _timed(v, g, 2.5)
    att = [t for t, m in timed if m.get_type() == "ATTITUDE"]
    assert att and min(att) >= boot.READY_S  # the tlogs' first ATTITUDE: 1.754 s
    assert any(t < 1.0 for t, m in timed if m.get_type() == "HEARTBEAT")


def test_ekf_flags_over_the_boot(fresh):
    v, g = fresh
    assert g.command(mavlink.MAV_CMD_SET_MESSAGE_INTERVAL, EKF, 1e5).result == mavlink.MAV_RESULT_ACCEPTED
    flags = [(t, m.flags) for t, m in _timed(v, g, 7.0) if m.get_type() == "EKF_STATUS_REPORT"]
    assert {f for t, f in flags if t < 5.0} == {mavlink.EKF_UNINITIALIZED}
    assert {f for t, f in flags if 5.0 <= t < 5.36} == {0}
    after = {f for t, f in flags if t >= 5.36}
    assert after == {boot.EKF_FLAGS_ALIGNED}
    assert boot.EKF_FLAGS_ALIGNED == 0xA7  # the booted-* tlogs: att, vel h/v, vert pos, const pos mode


def test_sys_status_health_over_the_boot(fresh):
    v, g = fresh
    g.command(mavlink.MAV_CMD_SET_MESSAGE_INTERVAL, mavlink.MAVLINK_MSG_ID_SYS_STATUS, 1e6)
    health = [(t, m.onboard_control_sensors_health) for t, m in _timed(v, g, 24.0, dt=0.05)
              if m.get_type() == "SYS_STATUS"]
    ahrs, prearm = mavlink.MAV_SYS_STATUS_AHRS, mavlink.MAV_SYS_STATUS_PREARM_CHECK
    assert all(not h & ahrs for t, h in health if t < 22.0)  # healthy ~22 s after boot (all four runs)
    assert all(h & ahrs for t, h in health if t >= 22.0) and health[-1][0] >= 22.0
    assert all(h & prearm for t, h in health if t >= 2.0)
    assert all(not h & prearm for t, h in health if t < 2.0)


def test_heading_from_dcm_then_unaligned_ekf_then_the_compass(make_vehicle, new_gcs):
    v = make_vehicle(initial_depth_m=1.0, initial_yaw_rad=0.3, boot_elapsed_s=0.0)
    g = new_gcs(v)
    g.command(mavlink.MAV_CMD_SET_MESSAGE_INTERVAL, ATT, 1e4)
    rows = []
    for _ in range(700):
        v.advance(0.01)
        ahrs = v.sim.sensors.attitude.value[2]  # the sample the tick's messages were built from
        rows += [(v.time_s, m.yaw, ahrs) for m in g.poll() if m.get_type() == "ATTITUDE"]
    off = np.array([(t, math.degrees(wrap_pi(y - ahrs))) for t, y, ahrs in rows])
    dcm = off[(off[:, 0] < boot.EKF_START_S), 1]
    unaligned = off[(off[:, 0] >= boot.EKF_START_S) & (off[:, 0] < boot.YAW_ALIGN_S), 1]
    aligned = off[off[:, 0] >= boot.YAW_ALIGN_S, 1]
    assert 0.3 < np.std(dcm) < 0.7 and abs(np.mean(dcm)) < 0.2  # DCM: noisier (0.5 deg assumed)
    assert np.allclose(unaligned, 9.1, atol=1e-3)  # +9.0 deg at the EKF start in the tlogs
    assert np.allclose(aligned, 0.0, atol=1e-3)  # -9.1 deg at the compass alignment
    yaw = np.degrees(np.unwrap([y for _, y, _ in rows]))
    t = np.array([t for t, _, _ in rows])
    jump_align = yaw[t >= boot.YAW_ALIGN_S][0] - yaw[t < boot.YAW_ALIGN_S][-1]
    assert jump_align == pytest.approx(-9.1, abs=0.3)


@pytest.mark.parametrize("arm_at, burst_from", [(2.3, 5.56), (12.0, 15.1)])
def test_in_flight_yaw_alignment_burst_after_arming(fresh, arm_at, burst_from):
    v, g = fresh
    _timed(v, g, arm_at)
    g.manual()
    assert g.arm().result == mavlink.MAV_RESULT_ACCEPTED
    warnings = [m.text for m in g.inbox if m.get_type() == "STATUSTEXT" and m.severity == mavlink.MAV_SEVERITY_WARNING]
    assert warnings == ["Backup location parameters are missing or zero", "Compass performance degraded"]
    texts = [(t, x) for t, x in _texts(_timed(v, g, 7.0, each=g.manual)) if "in-flight" in x]
    times = sorted({round(t, 2) for t, _ in texts})
    assert times[0] == pytest.approx(burst_from, abs=0.011)
    assert times[-1] - times[0] == pytest.approx(2.1, abs=0.011)  # every 0.1 s for 2.2 s
    assert len(texts) == 2 * len(times)  # IMU0 and IMU1


def test_a_booted_vehicle_has_its_boot_behind_it(make_vehicle, new_gcs):
    v = make_vehicle(boot_elapsed_s=boot.BOOTED_S)
    g = new_gcs(v)
    g.command(mavlink.MAV_CMD_SET_MESSAGE_INTERVAL, EKF, 1e5)
    timed = _timed(v, g, 1.0)
    assert not _texts(timed)
    att = [m for _, m in timed if m.get_type() == "ATTITUDE"]
    assert att[0].time_boot_ms == 30010  # time_boot_ms counts from power-on
    assert {m.flags for _, m in timed if m.get_type() == "EKF_STATUS_REPORT"} == {boot.EKF_FLAGS_ALIGNED}
    assert g.arm().result == mavlink.MAV_RESULT_ACCEPTED  # long past the boot refusal


def test_boot_elapsed_must_be_a_non_negative_time(make_vehicle):
    with pytest.raises(ValueError, match="boot_elapsed_s"):
        make_vehicle(boot_elapsed_s=-1.0)


def test_the_firmwares_heading_hold_follows_the_jumps(make_vehicle, new_gcs):
    """ALT_HOLD holds the EKF's heading: when it jumps, the vehicle turns (as the early-* runs did)."""
    v = make_vehicle(initial_depth_m=1.0, initial_yaw_rad=0.3, boot_elapsed_s=0.0)
    g = new_gcs(v)
    _timed(v, g, 2.3)
    g.manual()
    g.set_mode(2)
    assert g.arm().result == mavlink.MAV_RESULT_ACCEPTED
    true_yaw = {}
    for t_end in (3.7, 5.3, 8.0):
        _timed(v, g, t_end - v.time_s, each=g.manual)
        true_yaw[t_end] = math.degrees(v.sim.eta[5] - 0.3)
    assert abs(true_yaw[3.7]) < 1.0  # DCM: held
    # turned by the jump (-9.1 deg), the heading controller still settling 1.5 s after it
    assert -12.0 < true_yaw[5.3] < -7.0
    assert abs(true_yaw[8.0]) < 1.5  # back after the compass alignment
