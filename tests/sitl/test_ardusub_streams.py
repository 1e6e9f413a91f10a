"""Conformance: telemetry stream rates, SET_MESSAGE_INTERVAL, REQUEST_MESSAGE,
REQUEST_DATA_STREAM, per-link rates (simulated time, over bytes)."""

from __future__ import annotations

from collections import Counter
from itertools import pairwise

import pytest

from gcs.link.codec import mavlink

ATTITUDE = mavlink.MAVLINK_MSG_ID_ATTITUDE
VFR_HUD = mavlink.MAVLINK_MSG_ID_VFR_HUD


def _counts(g, seconds):
    return Counter(m.get_type() for m in g.run(seconds))


def _set_interval(g, msg_id, interval_us):
    return g.command(mavlink.MAV_CMD_SET_MESSAGE_INTERVAL, msg_id, interval_us).result


def test_default_rates(gcs):
    gcs.run(1.0)  # skip the start
    c = _counts(gcs, 10.0)
    expected = {
        "ATTITUDE": 100, "VFR_HUD": 100, "AHRS2": 100,
        "GLOBAL_POSITION_INT": 30, "LOCAL_POSITION_NED": 0,  # a stock vehicle: no positioning
        "SCALED_PRESSURE": 20, "SCALED_PRESSURE2": 20, "SERVO_OUTPUT_RAW": 20,
        "RC_CHANNELS": 20, "SYS_STATUS": 20, "HEARTBEAT": 10, "NAMED_VALUE_FLOAT": 20,
        "RAW_IMU": 20, "SCALED_IMU2": 20, "EKF_STATUS_REPORT": 30, "SYSTEM_TIME": 30,
    }
    for name, n in expected.items():
        assert abs(c[name] - n) <= 1, (name, c[name])


@pytest.mark.parametrize("hz", [50, 100, 200])
def test_attitude_interval_reaches_requested_rate(gcs, hz):
    assert _set_interval(gcs, ATTITUDE, 1e6 / hz) == mavlink.MAV_RESULT_ACCEPTED
    gcs.run(0.5)
    assert abs(_counts(gcs, 4.0)["ATTITUDE"] - 4 * hz) <= 2


def test_attitude_400hz_denied(gcs):
    assert _set_interval(gcs, ATTITUDE, 2500) == mavlink.MAV_RESULT_DENIED
    gcs.run(0.5)
    assert abs(_counts(gcs, 2.0)["ATTITUDE"] - 20) <= 1  # unchanged


@pytest.mark.parametrize("name", ["VFR_HUD", "SCALED_PRESSURE", "SCALED_PRESSURE2", "LOCAL_POSITION_NED"])
def test_other_messages_reach_50hz(gcs, name):
    gcs.vehicle.positioning = True  # LOCAL_POSITION_NED needs a DVL
    mid = getattr(mavlink, "MAVLINK_MSG_ID_" + name)
    assert _set_interval(gcs, mid, 20000) == mavlink.MAV_RESULT_ACCEPTED
    gcs.run(0.5)
    assert abs(_counts(gcs, 2.0)[name] - 100) <= 1
    assert _set_interval(gcs, mid, 10000) == mavlink.MAV_RESULT_DENIED  # 100 Hz too fast


def test_minus_one_disables_and_zero_restores(gcs):
    assert _set_interval(gcs, VFR_HUD, -1) == mavlink.MAV_RESULT_ACCEPTED
    gcs.run(0.2)
    assert _counts(gcs, 2.0)["VFR_HUD"] == 0
    assert _set_interval(gcs, VFR_HUD, 0) == mavlink.MAV_RESULT_ACCEPTED
    gcs.run(0.5)
    assert abs(_counts(gcs, 2.0)["VFR_HUD"] - 20) <= 1


def test_slower_interval(gcs):
    assert _set_interval(gcs, ATTITUDE, 500000) == mavlink.MAV_RESULT_ACCEPTED
    gcs.run(0.5)
    assert abs(_counts(gcs, 4.0)["ATTITUDE"] - 8) <= 1


def test_interval_for_unknown_message_denied(gcs):
    assert _set_interval(gcs, 9999, 100000) == mavlink.MAV_RESULT_DENIED


def test_get_message_interval(gcs):
    _set_interval(gcs, ATTITUDE, 20000)
    gcs.send(mavlink.MAVLink_command_long_message(1, 1, mavlink.MAV_CMD_GET_MESSAGE_INTERVAL, 0,
                                                  ATTITUDE, 0, 0, 0, 0, 0, 0))
    mi = gcs.of_type(gcs.poll(), "MESSAGE_INTERVAL")[-1]
    assert (mi.message_id, mi.interval_us) == (ATTITUDE, 20000)


def test_intervals_are_per_link(vehicle, new_gcs):
    g0 = new_gcs(vehicle)
    g1 = new_gcs(vehicle, link=vehicle.add_link())
    assert _set_interval(g1, ATTITUDE, 20000) == mavlink.MAV_RESULT_ACCEPTED
    assert not g0.of_type(g0.poll(), "COMMAND_ACK")  # the ACK went to link 1 only
    for _ in range(20):
        vehicle.advance(0.1)
    c0 = Counter(m.get_type() for m in g0.poll())
    c1 = Counter(m.get_type() for m in g1.poll())
    assert abs(c0["ATTITUDE"] - 20) <= 1 and abs(c1["ATTITUDE"] - 100) <= 1
    assert abs(c1["VFR_HUD"] - 20) <= 1  # other streams: defaults on every link


def test_request_message_sends_once(gcs):
    gcs.send(mavlink.MAVLink_command_long_message(1, 1, mavlink.MAV_CMD_REQUEST_MESSAGE, 0,
                                                  mavlink.MAVLINK_MSG_ID_AUTOPILOT_VERSION,
                                                  0, 0, 0, 0, 0, 0))
    msgs = gcs.poll()
    assert [m.get_type() for m in msgs] == ["COMMAND_ACK", "AUTOPILOT_VERSION"]
    assert msgs[0].result == mavlink.MAV_RESULT_ACCEPTED
    av = msgs[1]
    assert av.capabilities & mavlink.MAV_PROTOCOL_CAPABILITY_MAVLINK2
    assert av.flight_sw_version >> 24 == 4
    assert not gcs.of_type(gcs.run(3.0), "AUTOPILOT_VERSION")


def test_request_message_unknown_denied(gcs):
    ack = gcs.command(mavlink.MAV_CMD_REQUEST_MESSAGE, 9999)
    assert ack.result == mavlink.MAV_RESULT_DENIED


def test_request_data_stream_rewrites_group_and_parameter(gcs):
    gcs.send(mavlink.MAVLink_request_data_stream_message(
        1, 1, mavlink.MAV_DATA_STREAM_EXTRA1, 25, 1))
    assert gcs.vehicle.param("MAV1_EXTRA1") == 25
    assert gcs.vehicle.param("SR0_EXTRA1") == 25
    gcs.run(0.5)
    c = _counts(gcs, 2.0)
    assert abs(c["ATTITUDE"] - 50) <= 1 and abs(c["AHRS2"] - 50) <= 1
    assert abs(c["VFR_HUD"] - 20) <= 1  # EXTRA2: untouched
    gcs.send(mavlink.MAVLink_request_data_stream_message(1, 1, mavlink.MAV_DATA_STREAM_ALL, 0, 0))
    gcs.run(0.5)
    c = _counts(gcs, 2.0)
    assert set(c) == {"HEARTBEAT"}  # every group stopped


def test_stream_rate_parameter_changes_the_stream(gcs):
    gcs.send(mavlink.MAVLink_param_set_message(1, 1, b"SR0_POSITION", 10,
                                               mavlink.MAV_PARAM_TYPE_INT16))
    gcs.run(0.5)
    assert abs(_counts(gcs, 2.0)["GLOBAL_POSITION_INT"] - 20) <= 1


def test_heartbeat_interval_can_be_changed(gcs):
    assert _set_interval(gcs, mavlink.MAVLINK_MSG_ID_HEARTBEAT, 250000) == mavlink.MAV_RESULT_ACCEPTED
    gcs.run(0.5)
    assert abs(_counts(gcs, 2.0)["HEARTBEAT"] - 8) <= 1


def test_time_boot_ms_follows_simulated_time(gcs):
    msgs = gcs.of_type(gcs.run(5.0), "ATTITUDE")
    stamps = [m.time_boot_ms for m in msgs]
    boot_ms = 1000 * gcs.vehicle.boot_elapsed_s  # time_boot_ms counts from power-on
    assert 4900 <= stamps[-1] - boot_ms <= 5000
    assert all(b - a == 100 for a, b in pairwise(stamps))  # 10 Hz in simulated ms


# --- another station's REQUEST_DATA_STREAM against our SET_MESSAGE_INTERVAL (issue 13) -----

SCALED_PRESSURE2 = mavlink.MAVLINK_MSG_ID_SCALED_PRESSURE2
SERVO_OUTPUT_RAW = mavlink.MAVLINK_MSG_ID_SERVO_OUTPUT_RAW


def _rate_request(g, stream_id, rate_hz, start=1):
    g.send(mavlink.MAVLink_request_data_stream_message(1, 1, stream_id, rate_hz, start))


def test_request_data_stream_overrides_intervals_of_its_group_only(gcs):
    """ArduSub: REQUEST_DATA_STREAM re-initialises the intervals of its group's messages, so
    an earlier SET_MESSAGE_INTERVAL of those messages is lost; other groups keep theirs."""
    for mid in (ATTITUDE, SCALED_PRESSURE2):
        assert _set_interval(gcs, mid, 20000) == mavlink.MAV_RESULT_ACCEPTED
    gcs.run(0.5)
    c = _counts(gcs, 2.0)
    assert abs(c["ATTITUDE"] - 100) <= 1 and abs(c["SCALED_PRESSURE2"] - 100) <= 1
    _rate_request(gcs, mavlink.MAV_DATA_STREAM_EXTRA1, 4)  # ATTITUDE's group
    gcs.run(0.5)
    c = _counts(gcs, 5.0)
    assert abs(c["ATTITUDE"] - 20) <= 1  # 4 Hz: our 50 Hz interval is gone
    assert abs(c["SCALED_PRESSURE2"] - 250) <= 1  # RAW_SENS untouched: still 50 Hz


def test_request_data_stream_all_overrides_every_interval_on_that_link_only(vehicle, new_gcs):
    g0 = new_gcs(vehicle)
    g1 = new_gcs(vehicle, link=vehicle.add_link())
    for g in (g0, g1):
        assert _set_interval(g, ATTITUDE, 20000) == mavlink.MAV_RESULT_ACCEPTED
        assert _set_interval(g, SERVO_OUTPUT_RAW, 100000) == mavlink.MAV_RESULT_ACCEPTED
    _rate_request(g0, mavlink.MAV_DATA_STREAM_ALL, 4)  # MAVProxy's default request, on link 0
    for g in (g0, g1):
        g.poll()
    for _ in range(50):
        vehicle.advance(0.1)
    c0 = Counter(m.get_type() for m in g0.poll())
    c1 = Counter(m.get_type() for m in g1.poll())
    assert abs(c0["ATTITUDE"] - 20) <= 1 and abs(c0["SERVO_OUTPUT_RAW"] - 20) <= 1
    assert abs(c1["ATTITUDE"] - 250) <= 1 and abs(c1["SERVO_OUTPUT_RAW"] - 50) <= 1


def test_a_later_set_message_interval_wins_back(gcs):
    _rate_request(gcs, mavlink.MAV_DATA_STREAM_ALL, 4)
    gcs.run(0.5)
    assert abs(_counts(gcs, 5.0)["ATTITUDE"] - 20) <= 1
    assert _set_interval(gcs, ATTITUDE, 20000) == mavlink.MAV_RESULT_ACCEPTED
    gcs.run(0.5)
    c = _counts(gcs, 5.0)
    assert abs(c["ATTITUDE"] - 250) <= 1  # ours again...
    assert abs(c["SCALED_PRESSURE2"] - 20) <= 1  # ...and only for the message we set


def test_streams_off_keeps_the_heartbeat_and_an_interval_restarts_one_message(gcs):
    _rate_request(gcs, mavlink.MAV_DATA_STREAM_ALL, 0, start=0)
    gcs.run(0.5)
    c = _counts(gcs, 3.0)
    # PARAM_VALUE is no stream: a Bar30 reading above its boot pressure at the surface makes
    # the firmware re-zero and announce BARO<n>_GND_PRESS (AP_Baro::update_calibration)
    assert set(c) - {"PARAM_VALUE"} == {"HEARTBEAT"} and abs(c["HEARTBEAT"] - 3) <= 1
    assert all(m.param_id.endswith("_GND_PRESS") for m in gcs.inbox if m.get_type() == "PARAM_VALUE")
    assert _set_interval(gcs, ATTITUDE, 20000) == mavlink.MAV_RESULT_ACCEPTED
    gcs.run(0.5)
    c = _counts(gcs, 2.0)
    assert abs(c["ATTITUDE"] - 100) <= 1 and c["SCALED_PRESSURE2"] == 0


def test_messages_of_one_tick_go_in_ardupilots_order(gcs):
    """Within a tick the firmware sends in its ap_message order: ATTITUDE before the
    GLOBAL_POSITION_INT of the same millisecond (ArduSub 4.7 tlogs: 5,764 of 5,767 ticks), and
    both before the IMU and pressure messages. A sample-synchronous loop sees the attitude
    first and the depth of that tick after it."""
    for name in ("ATTITUDE", "GLOBAL_POSITION_INT", "SCALED_IMU2", "SCALED_PRESSURE2"):
        assert _set_interval(gcs, getattr(mavlink, "MAVLINK_MSG_ID_" + name), 20000) == mavlink.MAV_RESULT_ACCEPTED
    gcs.run(0.5)
    ticks: dict[int, list[str]] = {}
    for m in gcs.run(2.0, dt=0.001):
        if hasattr(m, "time_boot_ms") and m.get_type() != "SYSTEM_TIME":
            ticks.setdefault(m.time_boot_ms, []).append(m.get_type())
    order = ["ATTITUDE", "GLOBAL_POSITION_INT", "SCALED_IMU2", "SCALED_PRESSURE2"]
    full = [t for t in ticks.values() if set(order) <= set(t)]
    assert len(full) >= 90  # 50 Hz for 2 s
    for types in full:
        assert [t for t in types if t in order] == order, types
