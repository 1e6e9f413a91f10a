"""Conformance: pilot-input and GCS failsafes of the simulated ArduSub (over bytes)."""

from __future__ import annotations

from gcs.link.codec import mavlink

ALT_HOLD, SURFACE, MANUAL = 2, 9, 19


def _armed(make_vehicle, new_gcs, **params):
    v = make_vehicle(initial_depth_m=1.0, params=params or None)
    g = new_gcs(v)
    g.run(2.0)
    g.manual()
    assert g.arm().result == mavlink.MAV_RESULT_ACCEPTED
    return v, g


def test_lost_pilot_input_disarms_after_3s(make_vehicle, new_gcs):
    v, g = _armed(make_vehicle, new_gcs)
    g.run(1.0, each=g.manual)  # last MANUAL_CONTROL at t = 2.9 s
    msgs = g.run(2.9 + 1e-9, dt=0.05)  # to t_last + 2.95 s
    # nothing but the EKF's in-flight yaw alignment, which follows the first arming
    assert v.armed and not [t for t in g.texts(msgs) if "in-flight yaw alignment" not in t]
    msgs = g.run(0.1, dt=0.01)
    assert not v.armed
    assert "Lost manual control" in g.texts(msgs)
    st = [m for m in g.of_type(msgs, "STATUSTEXT") if m.text == "Lost manual control"][0]
    assert st.severity == mavlink.MAV_SEVERITY_CRITICAL


def test_pilot_failsafe_disarm_time_is_3s_after_last_input(make_vehicle, new_gcs):
    v, g = _armed(make_vehicle, new_gcs)
    g.manual()
    t_last = v.time_s
    while v.armed and v.time_s < t_last + 10:
        v.advance(0.01)
    assert abs((v.time_s - t_last) - 3.0) <= 0.011


def test_pilot_failsafe_sets_critical_status_until_input_returns(make_vehicle, new_gcs):
    v, g = _armed(make_vehicle, new_gcs)
    msgs = g.run(4.0)
    assert not v.armed
    hb = g.of_type(msgs, "HEARTBEAT")[-1]
    assert hb.system_status == mavlink.MAV_STATE_CRITICAL and hb.base_mode == 81
    g.manual()
    hb = g.of_type(g.run(1.0), "HEARTBEAT")[-1]
    assert hb.system_status == mavlink.MAV_STATE_STANDBY


def test_rc_override_also_feeds_the_pilot_timer(make_vehicle, new_gcs):
    v, g = _armed(make_vehicle, new_gcs)
    g.run(6.0, each=lambda: g.rc_override([65535] * 8))
    assert v.armed


def test_fs_pilot_input_1_neutralises_and_stays_armed(make_vehicle, new_gcs):
    v, g = _armed(make_vehicle, new_gcs, FS_PILOT_INPUT=1, RC_OVERRIDE_TIME=-1)
    g.rc_override([1500, 1500, 1500, 1500, 1800])  # forward, latched (never times out)
    msgs = g.run(3.5)
    assert v.armed
    assert "Lost manual control" in g.texts(msgs)
    assert v.channel(5) == 1500
    assert g.of_type(msgs, "HEARTBEAT")[-1].system_status == mavlink.MAV_STATE_CRITICAL


def test_fs_pilot_input_0_disabled(make_vehicle, new_gcs):
    v, g = _armed(make_vehicle, new_gcs, FS_PILOT_INPUT=0)
    msgs = g.run(8.0, each=g.heartbeat)  # heartbeats only: no pilot input
    assert v.armed and "Lost manual control" not in g.texts(msgs)


def test_fs_pilot_timeout_parameter(make_vehicle, new_gcs):
    v, g = _armed(make_vehicle, new_gcs, FS_PILOT_TIMEOUT=1.0)
    g.manual()
    g.run(0.9)
    assert v.armed
    g.run(0.2)
    assert not v.armed


def test_no_pilot_failsafe_while_disarmed(gcs):
    msgs = gcs.run(10.0)
    assert "Lost manual control" not in gcs.texts(msgs)
    assert gcs.of_type(msgs, "HEARTBEAT")[-1].system_status == mavlink.MAV_STATE_STANDBY


# --- GCS failsafe -------------------------------------------------------------------------------

def test_gcs_failsafe_disarms_5s_after_last_heartbeat(make_vehicle, new_gcs):
    v, g = _armed(make_vehicle, new_gcs, FS_PILOT_INPUT=0)
    g.heartbeat()
    t_last = v.time_s
    msgs = g.run(4.9)
    assert v.armed
    msgs += g.run(0.2, dt=0.01)
    assert not v.armed
    lost = [t for t in g.texts(msgs) if "heartbeat lost" in t]
    assert lost == ["MYGCS: 255, heartbeat lost"]
    assert 5.0 - 1e-6 <= v.time_s - t_last <= 5.2


def test_gcs_heartbeats_keep_it_alive(make_vehicle, new_gcs):
    v, g = _armed(make_vehicle, new_gcs, FS_PILOT_INPUT=0)
    g.run(12.0, dt=0.5, each=g.heartbeat)
    assert v.armed


def test_manual_control_also_counts_as_gcs_traffic(make_vehicle, new_gcs):
    v, g = _armed(make_vehicle, new_gcs)
    g.heartbeat()
    g.run(12.0, each=g.manual)
    assert v.armed


def test_heartbeat_from_other_sysid_does_not_count(make_vehicle, new_gcs):
    v, g = _armed(make_vehicle, new_gcs, FS_PILOT_INPUT=0)
    g.heartbeat()
    other = new_gcs(v, sysid=42)
    other.run(6.0, dt=0.5, each=other.heartbeat)
    assert not v.armed


def test_gcs_failsafe_needs_the_gcs_seen_once(make_vehicle, new_gcs):
    v = make_vehicle(initial_depth_m=1.0, params={"FS_PILOT_INPUT": 0})
    g = new_gcs(v)
    g.run(2.0)
    g.arm()  # a COMMAND_LONG is not GCS traffic for the failsafe
    msgs = g.run(10.0)
    assert v.armed and not [t for t in g.texts(msgs) if "heartbeat lost" in t]


def test_gcs_failsafe_only_while_armed(make_vehicle, new_gcs):
    v = make_vehicle(params={"FS_PILOT_INPUT": 0})
    g = new_gcs(v)
    g.heartbeat()
    msgs = g.run(8.0)
    assert not [t for t in g.texts(msgs) if "heartbeat lost" in t]
    assert g.of_type(msgs, "HEARTBEAT")[-1].system_status == mavlink.MAV_STATE_STANDBY


def test_gcs_failsafe_3_enters_alt_hold_and_stays(make_vehicle, new_gcs):
    v, g = _armed(make_vehicle, new_gcs, FS_PILOT_INPUT=0, FS_GCS_ENABLE=3)
    g.heartbeat()
    msgs = g.run(5.5)
    assert v.armed and v.mode == ALT_HOLD
    hb = g.of_type(msgs, "HEARTBEAT")[-1]
    assert hb.custom_mode == ALT_HOLD and hb.system_status == mavlink.MAV_STATE_CRITICAL
    g.heartbeat()  # traffic returns: failsafe clears, previous mode NOT restored
    hb = g.of_type(g.run(1.0), "HEARTBEAT")[-1]
    assert hb.custom_mode == ALT_HOLD and hb.system_status == mavlink.MAV_STATE_ACTIVE


def test_gcs_failsafe_4_surfaces(make_vehicle, new_gcs):
    v, g = _armed(make_vehicle, new_gcs, FS_PILOT_INPUT=0, FS_GCS_ENABLE=4)
    g.heartbeat()
    g.run(5.5)
    assert v.armed and v.mode == SURFACE
    g.run(10.0)
    assert v.sim.depth_m < 0.15


def test_gcs_failsafe_timeout_parameter_and_disable(make_vehicle, new_gcs):
    v, g = _armed(make_vehicle, new_gcs, FS_PILOT_INPUT=0, FS_GCS_TIMEOUT=2.0)
    g.heartbeat()
    g.run(2.1)
    assert not v.armed
    v, g = _armed(make_vehicle, new_gcs, FS_PILOT_INPUT=0, FS_GCS_ENABLE=0)
    g.heartbeat()
    g.run(10.0)
    assert v.armed and v.mode == MANUAL
