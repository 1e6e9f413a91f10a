"""Conformance: identity, heartbeat, modes and arming of the simulated ArduSub (over bytes)."""

from __future__ import annotations

import pytest

from gcs.link.codec import mavlink

MANUAL, STABILIZE, ALT_HOLD, SURFACE, ACRO = 19, 0, 2, 9, 1


def _last_heartbeat(g, seconds=1.0):
    hbs = g.of_type(g.run(seconds), "HEARTBEAT")
    assert hbs, f"no HEARTBEAT within {seconds} s"
    return hbs[-1]


def test_heartbeat_identity_and_boot_mode(gcs):
    msgs = gcs.run(3.0)
    hbs = gcs.of_type(msgs, "HEARTBEAT")
    assert len(hbs) == 3  # 1 Hz
    hb = hbs[-1]
    assert hb.get_srcSystem() == 1 and hb.get_srcComponent() == 1
    assert hb.type == mavlink.MAV_TYPE_SUBMARINE == 12
    assert hb.autopilot == mavlink.MAV_AUTOPILOT_ARDUPILOTMEGA == 3
    assert hb.custom_mode == MANUAL
    assert hb.base_mode == 81
    assert hb.system_status == mavlink.MAV_STATE_STANDBY == 3


def test_frames_are_mavlink2(gcs):
    gcs.vehicle.advance(1.0)
    data = gcs.vehicle.read_outgoing()
    pos, frames = 0, 0
    while pos < len(data):  # walk the frames: each starts with the MAVLink 2 magic 0xFD
        assert data[pos] == 0xFD
        pos += 12 + data[pos + 1] + (13 if data[pos + 2] & 1 else 0)
        frames += 1
    assert pos == len(data)
    assert frames == len(gcs.rx.decode(data)) > 10


def test_streams_start_without_gcs_heartbeat(gcs):
    msgs = gcs.run(1.0)
    assert gcs.of_type(msgs, "ATTITUDE")


def test_armed_heartbeat_base_mode_and_status(armed):
    v, g = armed
    hb = _last_heartbeat(g, 1.0 + 1e-9)
    assert hb.base_mode == 209
    assert hb.system_status == mavlink.MAV_STATE_ACTIVE == 4


def test_mode_change_is_acked_and_shows_in_next_heartbeat(gcs):
    gcs.run(1.0)
    ack = gcs.set_mode(ALT_HOLD)
    assert ack.result == mavlink.MAV_RESULT_ACCEPTED
    assert ack.target_system == 255 and ack.target_component == 190
    assert _last_heartbeat(gcs).custom_mode == ALT_HOLD
    assert gcs.vehicle.mode == ALT_HOLD


@pytest.mark.parametrize("mode", [STABILIZE, ACRO, ALT_HOLD, SURFACE, MANUAL])
def test_simulated_modes_are_accepted(gcs, mode):
    assert gcs.set_mode(mode).result == mavlink.MAV_RESULT_ACCEPTED
    assert _last_heartbeat(gcs).custom_mode == mode


def test_set_mode_without_custom_flag_is_denied(gcs):
    ack = gcs.command(mavlink.MAV_CMD_DO_SET_MODE, 0, ALT_HOLD)
    assert ack.result == mavlink.MAV_RESULT_DENIED
    assert gcs.vehicle.mode == MANUAL


@pytest.mark.parametrize("mode", [5, 6, 8, 99])
def test_invalid_mode_fails(gcs, mode):
    assert gcs.set_mode(mode).result == mavlink.MAV_RESULT_FAILED
    assert gcs.vehicle.mode == MANUAL


@pytest.mark.parametrize("mode", [3, 4, 7, 16, 20, 21])
def test_modes_needing_position_or_hardware_fail(gcs, mode):
    """AUTO, GUIDED, CIRCLE, POSHOLD need a position estimate; MOTOR_DETECT, SURFTRAK
    hardware the simulated vehicle lacks: FAILED, as on a vehicle without them."""
    assert gcs.set_mode(mode).result == mavlink.MAV_RESULT_FAILED
    assert _last_heartbeat(gcs).custom_mode == MANUAL


def test_set_mode_message_works_without_ack(gcs):
    gcs.send(mavlink.MAVLink_set_mode_message(1, mavlink.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED, STABILIZE))
    msgs = gcs.poll()
    assert not gcs.of_type(msgs, "COMMAND_ACK")
    assert _last_heartbeat(gcs).custom_mode == STABILIZE


def test_set_mode_command_int_also_works(gcs):
    gcs.send(mavlink.MAVLink_command_int_message(1, 1, 0, mavlink.MAV_CMD_DO_SET_MODE, 0, 0,
                                                 1, ALT_HOLD, 0, 0, 0, 0, 0))
    acks = gcs.of_type(gcs.poll(), "COMMAND_ACK")
    assert acks[-1].result == mavlink.MAV_RESULT_ACCEPTED
    assert gcs.vehicle.mode == ALT_HOLD


# --- arming -------------------------------------------------------------------------------

def test_boot_refusal_then_success(fresh):
    _v, gcs = fresh
    gcs.run(1.8)  # the firmware refused at 1.82 s after boot and armed at 2.33 s
    ack = gcs.arm()
    assert ack.result == mavlink.MAV_RESULT_FAILED
    assert any(t == "Arm: Battery 1 unhealthy" for t in gcs.texts(gcs.inbox))
    assert not gcs.vehicle.armed
    gcs.run(0.3)  # now 2.1 s after boot
    assert gcs.arm().result == mavlink.MAV_RESULT_ACCEPTED
    assert gcs.vehicle.armed
    assert _last_heartbeat(gcs).base_mode == 209


def test_force_arm_skips_the_boot_refusal(fresh):
    _v, gcs = fresh
    gcs.run(0.2)
    assert gcs.arm(force=True).result == mavlink.MAV_RESULT_ACCEPTED
    assert gcs.vehicle.armed


def test_arming_needs_throttle_centred(gcs):
    gcs.run(2.0)
    gcs.manual(z=800)  # ch3 = 1620 at gain 0.5
    assert gcs.arm().result == mavlink.MAV_RESULT_FAILED
    assert not gcs.vehicle.armed
    gcs.manual(z=500)
    assert gcs.arm().result == mavlink.MAV_RESULT_ACCEPTED


def test_arming_with_no_pilot_input_yet_is_allowed(gcs):
    gcs.run(2.0)
    assert gcs.arm().result == mavlink.MAV_RESULT_ACCEPTED


def test_arms_in_any_simulated_mode(gcs):
    gcs.run(2.0)
    gcs.set_mode(ALT_HOLD)
    assert gcs.arm().result == mavlink.MAV_RESULT_ACCEPTED
    hb = _last_heartbeat(gcs)
    assert (hb.base_mode, hb.custom_mode) == (209, ALT_HOLD)


def test_disarm_accepted(armed):
    v, g = armed
    assert g.disarm().result == mavlink.MAV_RESULT_ACCEPTED
    assert not v.armed
    assert _last_heartbeat(g).base_mode == 81


def test_arm_param1_other_than_0_or_1_is_not_arming(gcs):
    gcs.run(2.0)
    ack = gcs.command(mavlink.MAV_CMD_COMPONENT_ARM_DISARM, 0.5)
    assert ack.result != mavlink.MAV_RESULT_ACCEPTED
    assert not gcs.vehicle.armed


def test_arming_check_zero_skips_checks(make_vehicle, new_gcs):
    v = make_vehicle(params={"ARMING_CHECK": 0})
    g = new_gcs(v)
    g.run(0.1)
    assert g.arm().result == mavlink.MAV_RESULT_ACCEPTED


def test_boot_refusal_is_configurable(make_vehicle, new_gcs):
    v = make_vehicle(boot_refusal_s=0.0)
    g = new_gcs(v)
    g.run(0.1)
    assert g.arm().result == mavlink.MAV_RESULT_ACCEPTED


def test_commands_for_another_system_are_ignored(gcs):
    gcs.run(2.0)
    ack = gcs.command(mavlink.MAV_CMD_COMPONENT_ARM_DISARM, 1, target_system=2)
    assert ack is None
    assert not gcs.vehicle.armed
    assert gcs.vehicle.stats["not_for_us"] == 1


def test_unsupported_command(gcs):
    ack = gcs.command(mavlink.MAV_CMD_NAV_TAKEOFF, 0, 0, 0, 0, 0, 0, 10)
    assert ack.result == mavlink.MAV_RESULT_UNSUPPORTED


def test_sysid_and_compid_are_configurable(make_vehicle, new_gcs):
    v = make_vehicle(sysid=7)
    g = new_gcs(v)
    hb = g.of_type(g.run(1.0), "HEARTBEAT")[-1]
    assert hb.get_srcSystem() == 7
    assert v.param("SYSID_THISMAV") == 7
    g.run(1.0)
    assert g.arm() is None or not v.armed  # aimed at sysid 1: not for us
    g.send(mavlink.MAVLink_command_long_message(7, 1, 400, 0, 1, 0, 0, 0, 0, 0, 0))
    assert g.of_type(g.poll(), "COMMAND_ACK")[-1].result == mavlink.MAV_RESULT_ACCEPTED
