"""Conformance: MANUAL_CONTROL and RC_CHANNELS_OVERRIDE -> RC channels -> motors (over bytes)."""

from __future__ import annotations

import numpy as np
import pytest
from numpy.testing import assert_allclose

from gcs.link.codec import mavlink

#: ArduSub vectored-frame factors (roll, pitch, yaw, throttle, forward, lateral), M1..M6,
#: from the ArduSub notes; an independent copy to check the vehicle's mixing against.
FACTORS = np.array([
    [0, 0, +1, 0, -1, +1],
    [0, 0, -1, 0, -1, -1],
    [0, 0, -1, 0, +1, +1],
    [0, 0, +1, 0, +1, -1],
    [+1, 0, 0, -1, 0, 0],
    [-1, 0, 0, -1, 0, 0],
])


def request(g, msg_id):
    """MAV_CMD_REQUEST_MESSAGE; return the message sent in reply."""
    g.send(mavlink.MAVLink_command_long_message(1, 1, mavlink.MAV_CMD_REQUEST_MESSAGE, 0,
                                                msg_id, 0, 0, 0, 0, 0, 0))
    msgs = [m for m in g.poll() if m.get_msgId() == msg_id]
    assert msgs, f"no reply to REQUEST_MESSAGE {msg_id}"
    return msgs[-1]


def channels(g) -> list[int]:
    rc = request(g, mavlink.MAVLINK_MSG_ID_RC_CHANNELS)
    return [getattr(rc, f"chan{i}_raw") for i in range(1, 17)]


def servos(g) -> list[int]:
    so = request(g, mavlink.MAVLINK_MSG_ID_SERVO_OUTPUT_RAW)
    return [getattr(so, f"servo{i}_raw") for i in range(1, 7)]


def expected_pwm(roll=0.0, pitch=0.0, yaw=0.0, throttle=0.0, forward=0.0, lateral=0.0):
    out = np.clip(FACTORS @ np.array([roll, pitch, yaw, throttle, forward, lateral]), -1, 1)
    return 1500 + 400 * out


# --- pilot gain numbers -------------------------------------------------------------------

@pytest.mark.parametrize("field, value, ch, pwm", [
    ("z", 500, 3, 1500), ("z", 0, 3, 1300), ("z", 1000, 3, 1700),
    ("z", -500, 3, 1100), ("z", 1500, 3, 1900), ("z", 2000, 3, 1900),
    ("r", 1000, 4, 1700), ("r", -1000, 4, 1300), ("x", 1000, 5, 1700),
    ("x", -500, 5, 1400), ("y", 1000, 6, 1700), ("y", -1000, 6, 1300),
])
def test_manual_control_at_default_gain(gcs, field, value, ch, pwm):
    """Gain 0.5: ch3 = 1300 + 0.4 z; ch4/5/6 = 1500 + 0.2 (r/x/y); clamped 1100-1900."""
    kw = {"x": 0, "y": 0, "z": 500, "r": 0}
    kw[field] = value
    gcs.manual(**kw)
    assert channels(gcs)[ch - 1] == pwm


def test_manual_control_sets_all_eight_slots(gcs):
    gcs.manual(x=200, y=-300, z=700, r=400)
    ch = channels(gcs)
    assert ch[:8] == [1500, 1500, 1580, 1580, 1540, 1440, 1500, 1500]


def test_extension_fields_pitch_and_roll(gcs):
    gcs.manual(enabled_extensions=0b11, s=300, t=-200)
    assert channels(gcs)[:2] == [1800, 1300]
    gcs.manual(enabled_extensions=0, s=300, t=-200)  # not enabled: ignored
    assert channels(gcs)[:2] == [1500, 1500]
    gcs.manual(enabled_extensions=0b01, s=900, t=-200)
    assert channels(gcs)[:2] == [1900, 1500]  # 2400 clamped


@pytest.mark.parametrize("gain", [0.25, 1.0])
def test_js_gain_default_sets_boot_gain(make_vehicle, new_gcs, gain):
    g = new_gcs(make_vehicle(params={"JS_GAIN_DEFAULT": gain}))
    g.manual(z=1000, r=500)
    ch = channels(g)
    assert ch[2] == round(1500 + 0.8 * gain * 500)
    assert ch[3] == round(1500 + 0.4 * gain * 500)


def test_js_gain_default_constrained_to_min_max(make_vehicle, new_gcs):
    v = make_vehicle(params={"JS_GAIN_DEFAULT": 0.9, "JS_GAIN_MAX": 0.6, "JS_GAIN_STEPS": 1})
    g = new_gcs(v)
    g.manual(r=1000)
    assert channels(g)[3] == 1500 + 0.4 * 0.6 * 1000


def test_js_thr_gain_scales_throttle_only(make_vehicle, new_gcs):
    g = new_gcs(make_vehicle(params={"JS_THR_GAIN": 0.5}))
    g.manual(z=1000, r=1000)
    ch = channels(g)
    assert ch[2] == 1500 + 0.8 * 0.5 * 0.5 * 500
    assert ch[3] == 1700


def test_pilot_gain_streamed_as_named_value_float(gcs):
    msgs = gcs.of_type(gcs.run(2.0), "NAMED_VALUE_FLOAT")
    gains = [m for m in msgs if m.name == "PilotGain"]
    assert len(gains) == 4  # with EXTENDED_STATUS, 2 Hz
    assert_allclose([m.value for m in gains], 0.5)


def test_gain_buttons_step_the_gain(gcs):
    """Default buttons: 11 gain up, 12 gain down, in (MAX - MIN) / (STEPS - 1) steps."""
    gcs.manual(buttons=1 << 11)
    gcs.manual(buttons=1 << 11)  # held: no second step
    gcs.manual(buttons=0)
    assert gcs.vehicle.pilot_gain == pytest.approx(0.75)
    assert "#Gain: 75%" in gcs.texts(gcs.poll() + gcs.inbox)
    gcs.manual(z=1000)
    assert channels(gcs)[2] == 1500 + 0.8 * 0.75 * 500
    for _ in range(3):
        gcs.manual(buttons=1 << 12)
        gcs.manual(buttons=0)
    assert gcs.vehicle.pilot_gain == pytest.approx(0.25)  # floor JS_GAIN_MIN
    msgs = gcs.of_type(gcs.run(1.0), "NAMED_VALUE_FLOAT")
    assert msgs[-1].value == pytest.approx(0.25)


def test_arm_and_mode_buttons(gcs):
    gcs.run(2.0)
    gcs.manual(buttons=1 << 6)  # arm
    assert gcs.vehicle.armed
    gcs.manual(buttons=1 << 2)  # depth hold
    assert gcs.vehicle.mode == 2
    gcs.manual(buttons=1 << 3)  # stabilize
    assert gcs.vehicle.mode == 0
    gcs.manual(buttons=1 << 4)  # disarm
    assert not gcs.vehicle.armed


# --- who is obeyed ---------------------------------------------------------------------------

def test_manual_control_z800_raises_the_vehicle(armed):
    v, g = armed
    d0 = v.sim.depth_m
    g.run(2.0, each=lambda: g.manual(z=800))
    assert v.sim.depth_m < d0 - 0.25


def test_manual_control_from_other_sysid_is_ignored(armed, make_vehicle, new_gcs):
    v, g = armed
    intruder = new_gcs(v, sysid=1, compid=1)
    intruder.run(2.0, each=lambda: intruder.manual(z=800))
    assert channels(g)[2] == 1500
    assert servos(g) == [1500] * 6
    assert v.stats["ignored_foreign"] == 20
    # the same vehicle left alone (same seed) ends exactly where this one does
    twin = make_vehicle(initial_depth_m=1.0)
    tg = new_gcs(twin)
    tg.run(2.0)
    tg.manual()
    tg.arm()
    tg.run(2.0)
    assert v.sim.depth_m == pytest.approx(twin.sim.depth_m, abs=1e-9)


def test_manual_control_aimed_elsewhere_is_ignored(gcs):
    gcs.manual(z=1000, target=2)
    gcs.manual(z=1000, target=0)  # ArduSub wants its own sysid exactly
    assert channels(gcs)[2] == 1500
    assert gcs.vehicle.stats["ignored_foreign"] == 2


def test_rc_override_from_other_sysid_is_ignored(gcs, new_gcs):
    other = new_gcs(gcs.vehicle, sysid=200)
    other.rc_override([1500, 1500, 1800])
    assert channels(gcs)[2] == 1500
    assert gcs.vehicle.stats["ignored_foreign"] == 1


def test_gcs_sysid_parameter_decides_who_is_obeyed(make_vehicle, new_gcs):
    v = make_vehicle(params={"SYSID_MYGCS": 200})
    g255, g200 = new_gcs(v), new_gcs(v, sysid=200)
    g255.manual(z=1000)
    assert channels(g255)[2] == 1500
    g200.manual(z=1000)
    assert channels(g255)[2] == 1700


# --- RC override semantics ----------------------------------------------------------------------

def test_rc_override_sets_channels_without_gain(gcs):
    gcs.rc_override([1600, 1400, 1800, 1650, 1900, 1100, 1234, 1876])
    assert channels(gcs)[:8] == [1600, 1400, 1800, 1650, 1900, 1100, 1234, 1876]


def test_rc_override_65535_unchanged_and_0_releases(gcs):
    gcs.rc_override([1500, 1500, 1800, 1500, 1700])
    gcs.rc_override([65535, 65535, 65535, 65535, 65535])
    assert channels(gcs)[2] == 1800 and channels(gcs)[4] == 1700
    gcs.rc_override([65535, 65535, 0, 65535, 65535])
    ch = channels(gcs)
    assert ch[2] == 1500 and ch[4] == 1700


def test_rc_override_high_channels_release_with_65534(gcs):
    gcs.rc_override([65535] * 8 + [1700, 1800])
    assert channels(gcs)[8:10] == [1700, 1800]
    gcs.rc_override([65535] * 8 + [0, 65535])  # 0 and 65535 leave ch9-18 alone
    assert channels(gcs)[8:10] == [1700, 1800]
    gcs.rc_override([65535] * 8 + [65534, 1600])
    assert channels(gcs)[8:10] == [1500, 1600]


def test_rc_override_times_out_after_rc_override_time(make_vehicle, new_gcs):
    v = make_vehicle(params={"FS_PILOT_INPUT": 0})
    g = new_gcs(v)
    g.rc_override([1500, 1500, 1800])
    g.run(2.9)
    assert channels(g)[2] == 1800
    g.run(0.2)
    assert channels(g)[2] == 1500


def test_rc_override_time_negative_never_times_out(make_vehicle, new_gcs):
    v = make_vehicle(params={"FS_PILOT_INPUT": 0, "RC_OVERRIDE_TIME": -1})
    g = new_gcs(v)
    g.rc_override([1500, 1500, 1800])
    g.run(10.0)
    assert channels(g)[2] == 1800


def test_manual_control_and_override_last_wins(gcs):
    gcs.manual(z=1000)
    assert channels(gcs)[2] == 1700
    gcs.rc_override([65535, 65535, 1550])
    assert channels(gcs)[2] == 1550
    gcs.manual(z=0)
    assert channels(gcs)[2] == 1300


# --- channels -> motors -------------------------------------------------------------------------

def _servos_after(g, chans):
    g.rc_override(chans)
    g.run(0.02)
    return servos(g)


def test_full_throttle_pwm_in_servo_output_raw(armed):
    v, g = armed
    g.manual(z=1500)  # ch3 1900: throttle +1 (up)
    g.run(0.02)
    assert servos(g) == [1500, 1500, 1500, 1500, 1100, 1100]
    assert_allclose(v.sim.pwm_us, [1500, 1500, 1500, 1500, 1100, 1100])
    so = g.of_type(g.run(1.0), "SERVO_OUTPUT_RAW")
    assert len(so) == 2 and so[-1].servo5_raw == 1100  # the 2 Hz stream shows it too


@pytest.mark.parametrize("ch, pwm, demand", [
    (5, 1700, {"forward": 0.5}), (6, 1300, {"lateral": -0.5}), (4, 1900, {"yaw": 1.0}),
    (2, 1600, {"roll": 0.25}), (3, 1200, {"throttle": -0.75}),
])
def test_manual_mode_mixes_like_ardusub(armed, ch, pwm, demand):
    v, g = armed
    chans = [1500] * 6
    chans[ch - 1] = pwm
    assert_allclose(_servos_after(g, chans), expected_pwm(**demand))


def test_combined_demands_clamp_per_motor(armed):
    v, g = armed
    got = _servos_after(g, [1500, 1500, 1500, 1900, 1900, 1900])  # yaw + forward + lateral
    assert_allclose(got, expected_pwm(yaw=1, forward=1, lateral=1))
    assert got[0] == 1500 + 400 * 1 and got[1] == 1100  # M1 clamped at +1, M2 at -1


def test_manual_mode_has_no_dead_zone(armed):
    """MANUAL passes norm_input() = (pwm - 1500) / 400 straight to the mixer."""
    v, g = armed
    assert_allclose(_servos_after(g, [1500, 1500, 1500, 1500, 1520]), expected_pwm(forward=0.05))
    assert_allclose(_servos_after(g, [1500, 1500, 1500, 1530, 1500]), expected_pwm(yaw=0.075))
    assert_allclose(_servos_after(g, [1500, 1500, 1490, 1500, 1500]), expected_pwm(throttle=-0.025))


def test_stabilized_yaw_stick_dead_zone_40us(armed):
    """STABILIZE reads the yaw stick through RC4_DZ (40 us): inside it, no turn is asked."""
    v, g = armed
    g.set_mode(0)
    g.rc_override([1500, 1500, 1500, 1539])
    g.run(1.0)
    assert abs(v.sim.nu[5]) < 0.02  # rad/s: heading held
    g.rc_override([1500, 1500, 1500, 1600])
    g.run(1.0)
    assert v.sim.nu[5] > 0.1


def test_dead_zone_parameter(make_vehicle, new_gcs):
    v = make_vehicle(initial_depth_m=1.0, params={"RC4_DZ": 150})
    g = new_gcs(v)
    g.run(2.0)
    g.set_mode(0)
    g.arm()
    g.rc_override([1500, 1500, 1500, 1640])
    g.run(1.0)
    assert abs(v.sim.nu[5]) < 0.02


def test_entering_manual_neutralises_the_sticks(armed):
    v, g = armed
    g.set_mode(0)
    g.rc_override([1500, 1500, 1500, 1500, 1700])
    g.set_mode(19)
    assert channels(g)[4] == 1500


def test_disarmed_motors_stay_neutral(gcs):
    gcs.manual(z=1500, x=1000, r=1000)
    gcs.run(0.5)
    assert servos(gcs) == [1500] * 6
    assert_allclose(gcs.vehicle.sim.pwm_us, 1500)
