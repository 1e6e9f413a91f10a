"""Conformance: what the flight modes do to the vehicle (commands over bytes, truth checked)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from gcs.link.codec import mavlink

STABILIZE, ACRO, ALT_HOLD, SURFACE, MANUAL = 0, 1, 2, 9, 19


def _armed_in(make_vehicle, new_gcs, mode, depth=1.0, yaw=0.0, **params):
    v = make_vehicle(initial_depth_m=depth, initial_yaw_rad=yaw, params=params or None)
    g = new_gcs(v)
    g.run(2.0)
    g.manual()
    assert g.set_mode(mode).result == mavlink.MAV_RESULT_ACCEPTED
    assert g.arm().result == mavlink.MAV_RESULT_ACCEPTED
    return v, g


def _yaw_deg(v):
    return math.degrees(v.sim.eta[5])


def _wrap_deg(a):
    return (a + 180.0) % 360.0 - 180.0


def _track(v, g, seconds, **stick):
    """Stream MANUAL_CONTROL at 10 Hz; return arrays of (t, depth, yaw_deg, r_deg_s)."""
    rows = []

    def each():
        g.manual(**stick)
        rows.append((v.time_s, v.sim.depth_m, _yaw_deg(v), math.degrees(v.sim.nu[5])))

    g.run(seconds, each=each)
    return np.array(rows)


def test_manual_neutral_drifts_up_with_buoyancy(make_vehicle, new_gcs):
    v, g = _armed_in(make_vehicle, new_gcs, MANUAL)
    log = _track(v, g, 3.0)
    assert log[-1, 1] < 1.0 - 0.1  # positively buoyant: rises with sticks centred


def test_manual_z0_dives_and_z1000_climbs(make_vehicle, new_gcs):
    v, g = _armed_in(make_vehicle, new_gcs, MANUAL)
    log = _track(v, g, 2.0, z=0)
    assert log[-1, 1] - log[0, 1] > 0.5
    log = _track(v, g, 2.0, z=1000)
    assert log[-1, 1] < log[0, 1] - 0.3


def test_manual_r_positive_turns_clockwise(make_vehicle, new_gcs):
    v, g = _armed_in(make_vehicle, new_gcs, MANUAL)
    log = _track(v, g, 2.0, r=1000)
    assert log[-1, 3] > 30.0  # deg/s, yaw increasing


def test_stabilize_yaw_rate_then_heading_hold(make_vehicle, new_gcs):
    v, g = _armed_in(make_vehicle, new_gcs, STABILIZE)
    log = _track(v, g, 3.0, r=400)
    assert log[-1, 3] > 20.0
    turned = _wrap_deg(log[-1, 2] - log[0, 2])
    assert turned > 40.0
    log = _track(v, g, 8.0)
    held = log[30:, 2]  # after 3 s of settling
    assert np.ptp(held) < 1.5  # deg
    assert abs(log[-1, 3]) < 2.0


def test_stabilize_holds_heading_against_a_yaw_disturbance(make_vehicle, new_gcs):
    v, g = _armed_in(make_vehicle, new_gcs, STABILIZE, yaw=math.radians(100))
    _track(v, g, 1.0)
    yaw0 = _yaw_deg(v)
    v.sim.apply_disturbance([0, 0, 0, 0, 0, 1.0], 4.0)  # 1 N m clockwise for 4 s
    log = _track(v, g, 8.0)
    assert abs(_wrap_deg(log[-1, 2] - yaw0)) < 2.0
    # in MANUAL the same torque turns it freely
    v2, g2 = _armed_in(make_vehicle, new_gcs, MANUAL, yaw=math.radians(100))
    _track(v2, g2, 1.0)
    v2.sim.apply_disturbance([0, 0, 0, 0, 0, 1.0], 4.0)
    log2 = _track(v2, g2, 8.0)
    assert abs(_wrap_deg(log2[-1, 2] - 100.0)) > 20.0


def test_stabilize_throttle_passes_through(make_vehicle, new_gcs):
    v, g = _armed_in(make_vehicle, new_gcs, STABILIZE)
    _track(v, g, 0.2, z=1500)
    # full down; the roll loop's answer to the AHRS noise and the gyro's bias moves a motor by ~1 us
    assert np.all(np.abs(v.sim.pwm_us[4:] - 1100) <= 3)


def test_stabilize_levels_roll(make_vehicle, new_gcs):
    v, g = _armed_in(make_vehicle, new_gcs, STABILIZE)
    v.sim.apply_disturbance([0, 0, 0, 2.0, 0, 0], 3.0)  # heel it to starboard
    _track(v, g, 3.0)
    roll_stab = abs(v.sim.eta[3])
    v2, g2 = _armed_in(make_vehicle, new_gcs, MANUAL)
    v2.sim.apply_disturbance([0, 0, 0, 2.0, 0, 0], 3.0)
    _track(v2, g2, 3.0)
    assert roll_stab < 0.5 * abs(v2.sim.eta[3])


def test_acro_yaw_rate_without_heading_hold(make_vehicle, new_gcs):
    v, g = _armed_in(make_vehicle, new_gcs, ACRO)
    log = _track(v, g, 2.0, r=400)
    assert log[-1, 3] > 20.0


def test_alt_hold_holds_depth_to_about_a_centimetre(make_vehicle, new_gcs):
    v, g = _armed_in(make_vehicle, new_gcs, ALT_HOLD)
    d0 = v.sim.depth_m
    log = _track(v, g, 20.0)
    assert np.max(np.abs(log[50:, 1] - d0)) < 0.01  # after 5 s
    assert abs(np.mean(log[50:, 1]) - d0) < 0.005


@pytest.mark.parametrize("z", [400, 450, 550, 600])
def test_alt_hold_throttle_dead_band(make_vehicle, new_gcs, z):
    v, g = _armed_in(make_vehicle, new_gcs, ALT_HOLD)
    d0 = v.sim.depth_m
    log = _track(v, g, 8.0, z=z)
    assert abs(log[-1, 1] - d0) < 0.01


def test_alt_hold_climb_rate_from_stick(make_vehicle, new_gcs):
    """Gain 0.5, z = 1000: RC3 1700 = control 750, THR_DZ 100: 0.5 m/s * 150 / 400."""
    v, g = _armed_in(make_vehicle, new_gcs, ALT_HOLD, depth=2.0)
    log = _track(v, g, 4.0, z=1000)
    rate = -(log[-1, 1] - log[-11, 1]) / (log[-1, 0] - log[-11, 0])
    assert rate == pytest.approx(0.1875, abs=0.03)
    log = _track(v, g, 4.0, z=0)
    rate = (log[-1, 1] - log[-11, 1]) / (log[-1, 0] - log[-11, 0])
    assert rate == pytest.approx(0.1875, abs=0.03)
    # and it holds the new depth after release
    _track(v, g, 4.0)
    d1 = v.sim.depth_m
    log = _track(v, g, 6.0)
    assert np.max(np.abs(log[:, 1] - d1)) < 0.015


def test_alt_hold_pilot_speed_up_parameter(make_vehicle, new_gcs):
    v, g = _armed_in(make_vehicle, new_gcs, ALT_HOLD, depth=3.0, PILOT_SPEED_UP=100)
    log = _track(v, g, 3.0, z=1500)  # full stick: RC3 1900 = control 1000
    rate = -(log[-1, 1] - log[-11, 1]) / (log[-1, 0] - log[-11, 0])
    assert rate == pytest.approx(1.0, abs=0.1)


def test_alt_hold_keeps_its_target_below_the_surface(make_vehicle, new_gcs):
    v, g = _armed_in(make_vehicle, new_gcs, ALT_HOLD, depth=0.0)
    _track(v, g, 10.0)
    assert v.sim.depth_m == pytest.approx(0.15, abs=0.02)  # SURFACE_DEPTH -10 cm, 5 cm below


def test_set_position_target_global_int_moves_the_depth_target(make_vehicle, new_gcs):
    v, g = _armed_in(make_vehicle, new_gcs, ALT_HOLD)
    mask = 0b110111111011  # only z used

    def each():
        g.manual()
        g.send(mavlink.MAVLink_set_position_target_global_int_message(
            0, 1, 1, mavlink.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT, mask, 0, 0, -1.5,
            0, 0, 0, 0, 0, 0, 0, 0))

    g.run(6.0, dt=0.2, each=each)
    assert v.sim.depth_m == pytest.approx(1.5, abs=0.01)


def test_position_target_ignored_outside_alt_hold(make_vehicle, new_gcs):
    v, g = _armed_in(make_vehicle, new_gcs, STABILIZE)
    g.send(mavlink.MAVLink_set_position_target_global_int_message(
        0, 1, 1, mavlink.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT, 0b110111111011, 0, 0, -1.5,
        0, 0, 0, 0, 0, 0, 0, 0))
    g.set_mode(ALT_HOLD)
    d0 = v.sim.depth_m
    _track(v, g, 5.0)
    assert v.sim.depth_m == pytest.approx(d0, abs=0.01)


def test_set_attitude_target_heading_honoured_for_5s(make_vehicle, new_gcs):
    v, g = _armed_in(make_vehicle, new_gcs, ALT_HOLD)
    yaw_t = math.radians(60)
    q = [math.cos(yaw_t / 2), 0, 0, math.sin(yaw_t / 2)]
    g.send(mavlink.MAVLink_set_attitude_target_message(0, 1, 1, 0b00000111, q, 0, 0, 0, 0.5))
    _track(v, g, 4.0)
    assert _yaw_deg(v) == pytest.approx(60.0, abs=2.0)


def test_surface_mode_goes_up(make_vehicle, new_gcs):
    v, g = _armed_in(make_vehicle, new_gcs, MANUAL, depth=3.0)
    g.set_mode(SURFACE)
    log = _track(v, g, 4.0, z=0)  # sticks ignored
    assert np.all(np.diff(log[5:, 1]) < 0.0)
    log = _track(v, g, 8.0)
    assert np.max(log[-40:, 1]) < 0.2 and np.min(log[-40:, 1]) < 0.05  # at the surface


def test_mode_change_while_armed_takes_effect(make_vehicle, new_gcs):
    v, g = _armed_in(make_vehicle, new_gcs, MANUAL)
    _track(v, g, 1.0)
    g.set_mode(ALT_HOLD)
    d0 = v.sim.depth_m
    log = _track(v, g, 8.0)
    assert abs(log[-1, 1] - d0) < 0.02
