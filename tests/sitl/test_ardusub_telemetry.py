"""Conformance: what the telemetry says (depth, altitudes, heading, battery) against the truth."""

from __future__ import annotations

import math

import numpy as np
import pytest
from numpy.testing import assert_allclose

from gcs.link.codec import mavlink
from sitl.ardusub.boot import BOOTED_S
from sitl.ardusub.navigation import ORIGIN_OFFSET_M

RHO_G = 1000.0 * 9.81  # the default sim water (kg/m^3) and gravity (m/s^2)
SURFACE_PA = 101325.0  # the default sim surface pressure


def _hold_at(make_vehicle, new_gcs, depth, **kw):
    v = make_vehicle(initial_depth_m=depth, **kw)
    g = new_gcs(v)
    g.run(2.0)
    g.manual()
    g.set_mode(2)
    g.arm()
    return v, g


def test_depth_agrees_across_messages_and_truth(make_vehicle, new_gcs):
    v, g = _hold_at(make_vehicle, new_gcs, 2.0, ekf_origin_s=3.0, positioning=True)
    g.run(2.0, each=g.manual)
    rows = []
    for _ in range(30):
        g.manual()
        v.advance(0.1)
        msgs = g.poll()
        truth = v.sim.depth_m
        for m in msgs:
            t = m.get_type()
            if t == "VFR_HUD":
                rows.append(("vfr", -m.alt, truth))
            elif t == "GLOBAL_POSITION_INT":
                rows.append(("gpi_alt", -m.alt / 1000.0, truth))
                rows.append(("gpi_rel", -m.relative_alt / 1000.0, truth))
            elif t == "SCALED_PRESSURE2":
                rows.append(("bar30", (m.press_abs * 100.0 - SURFACE_PA) / RHO_G, truth))
            elif t == "SCALED_PRESSURE":
                rows.append(("baro", (m.press_abs * 100.0 - SURFACE_PA) / RHO_G, truth))
            elif t == "LOCAL_POSITION_NED":
                rows.append(("lpn", m.z - ORIGIN_OFFSET_M, truth))
            elif t == "AHRS2":
                rows.append(("ahrs2", -m.altitude, truth))
    kinds = {r[0] for r in rows}
    assert kinds == {"vfr", "gpi_alt", "gpi_rel", "bar30", "baro", "lpn", "ahrs2"}
    for kind in kinds:
        got = np.array([r[1] for r in rows if r[0] == kind])
        truth = np.array([r[2] for r in rows if r[0] == kind])
        # Bar30 noise 2 mm (1 sigma), 1 mm resolution; ArduSub's 9800 Pa/m against the
        # sim's 9810 adds 0.1 % (2 mm at 2 m); the EKF depth filters the Bar30
        assert_allclose(got, truth, atol=0.012, err_msg=kind)


def test_altitudes_read_zero_until_ekf_origin(make_vehicle, new_gcs):
    # with a DVL, the origin 15 s after power-on (the vehicle starts BOOTED_S after it)
    v, g = _hold_at(make_vehicle, new_gcs, 1.0, positioning=True, ekf_origin_s=BOOTED_S + 15.0)
    g.run(5.0, each=g.manual)  # settle the depth hold
    msgs = g.run(5.0, each=g.manual)
    depth_mm = 1000.0 * v.sim.depth_m
    assert depth_mm > 500.0
    vfr = g.of_type(msgs, "VFR_HUD")
    gpi = g.of_type(msgs, "GLOBAL_POSITION_INT")
    assert all(m.alt == 0 for m in vfr)
    assert all(m.alt == 0 and m.lat == 0 and m.lon == 0 for m in gpi)
    assert_allclose([m.relative_alt for m in gpi], -depth_mm, atol=15)  # valid before the origin
    msgs = g.run(4.0, each=g.manual)  # past the origin
    depth_m = v.sim.depth_m
    vfr, gpi = g.of_type(msgs, "VFR_HUD"), g.of_type(msgs, "GLOBAL_POSITION_INT")
    assert vfr[-1].alt == pytest.approx(-depth_m, abs=0.015)
    assert gpi[-1].alt == pytest.approx(-1000 * depth_m, abs=15) and gpi[-1].lat != 0
    assert v.ekf_origin_set


def test_heading_conventions_at_185_degrees(make_vehicle, new_gcs):
    v = make_vehicle(initial_yaw_rad=math.radians(185.0))
    g = new_gcs(v)
    msgs = g.run(1.0)
    att = g.of_type(msgs, "ATTITUDE")[-1]
    assert att.yaw == pytest.approx(math.radians(185.0) - 2 * math.pi, abs=0.01)  # -3.05 rad
    assert -math.pi < att.yaw <= math.pi
    assert g.of_type(msgs, "VFR_HUD")[-1].heading in (184, 185)
    assert g.of_type(msgs, "GLOBAL_POSITION_INT")[-1].hdg == pytest.approx(18500, abs=60)
    assert g.of_type(msgs, "AHRS2")[-1].yaw == pytest.approx(att.yaw, abs=0.01)


@pytest.mark.parametrize("yaw_deg", [0.0, 90.0, 359.5, -90.0])
def test_heading_ranges(make_vehicle, new_gcs, yaw_deg):
    g = new_gcs(make_vehicle(initial_yaw_rad=math.radians(yaw_deg)))
    msgs = g.run(1.0)
    for m in g.of_type(msgs, "VFR_HUD"):
        assert 0 <= m.heading <= 359
    for m in g.of_type(msgs, "GLOBAL_POSITION_INT"):
        assert 0 <= m.hdg <= 35999
    exp = yaw_deg % 360.0
    hdg = g.of_type(msgs, "GLOBAL_POSITION_INT")[-1].hdg / 100.0
    assert min(abs(hdg - exp), 360 - abs(hdg - exp)) < 0.6


def test_surface_pressure_and_ground_calibration(gcs):
    msgs = gcs.run(1.0)
    sp2 = gcs.of_type(msgs, "SCALED_PRESSURE2")[-1]
    assert sp2.press_abs == pytest.approx(SURFACE_PA / 100.0, abs=0.5)  # hPa
    assert 500 <= sp2.temperature <= 3000  # cdegC, water
    gpi = gcs.of_type(msgs, "GLOBAL_POSITION_INT")[-1]
    assert abs(gpi.relative_alt) <= 10  # mm: calibrated to read 0 at the surface


def test_baro_spec_grav_scales_the_depth(make_vehicle, new_gcs):
    g = new_gcs(make_vehicle(initial_depth_m=2.0, params={"BARO_SPEC_GRAV": 1.025}))
    gpi = g.of_type(g.run(0.5), "GLOBAL_POSITION_INT")[-1]
    expected = 2.0 * RHO_G / (9800.0 * 1.025)
    assert -gpi.relative_alt / 1000.0 == pytest.approx(expected, abs=0.008)


def _rotation_ned_from_body(phi, theta, psi):
    """Fossen's R(Theta): body -> NED (ZYX Euler angles)."""
    cf, sf, ct, st, cp, sp = (math.cos(phi), math.sin(phi), math.cos(theta), math.sin(theta),
                              math.cos(psi), math.sin(psi))
    return np.array([
        [cp * ct, -sp * cf + cp * st * sf, sp * sf + cp * cf * st],
        [sp * ct, cp * cf + sf * st * sp, -cp * sf + st * sp * cf],
        [-st, ct * sf, ct * cf],
    ])


def test_local_position_and_velocity_ned(make_vehicle, new_gcs):
    v, g = _hold_at(make_vehicle, new_gcs, 1.0, initial_yaw_rad=math.radians(90.0), positioning=True)
    # a short burst: at full forward speed the simulated hull pitches over (see the report)
    g.run(1.5, each=lambda: g.manual(x=1000))  # forward, heading east
    g.poll()
    g.send(mavlink.MAVLink_command_long_message(1, 1, mavlink.MAV_CMD_REQUEST_MESSAGE, 0,
                                                mavlink.MAVLINK_MSG_ID_LOCAL_POSITION_NED,
                                                0, 0, 0, 0, 0, 0))
    lpn = g.of_type(g.poll(), "LOCAL_POSITION_NED")[-1]  # built now: compare with the truth now
    eta, nu = v.sim.eta, v.sim.nu
    vel = _rotation_ned_from_body(*eta[3:]) @ nu[:3]
    assert lpn.vy > 0.3 and abs(lpn.vx) < 0.2 * lpn.vy  # moving east
    # the DVL's last ping (8 Hz, 5 mm/s noise) and its dead reckoning; z: the EKF's depth
    assert (lpn.vx, lpn.vy, lpn.vz) == pytest.approx(tuple(vel), abs=0.06)
    # each ping held until the next: on average 1/16 s behind, ~0.09 m at 1.4 m/s
    assert (lpn.x, lpn.y) == pytest.approx(tuple(eta[:2]), abs=0.12)
    assert lpn.y < eta[1]  # behind, not ahead
    assert lpn.z == pytest.approx(eta[2] + ORIGIN_OFFSET_M, abs=0.012)
    g.send(mavlink.MAVLink_command_long_message(1, 1, mavlink.MAV_CMD_REQUEST_MESSAGE, 0,
                                                mavlink.MAVLINK_MSG_ID_VFR_HUD, 0, 0, 0, 0, 0, 0))
    vfr = g.of_type(g.poll(), "VFR_HUD")[-1]
    assert vfr.groundspeed == pytest.approx(math.hypot(vel[0], vel[1]), abs=1e-4)
    assert vfr.climb == pytest.approx(-vel[2], abs=1e-4)


def test_vfr_climb_and_throttle(make_vehicle, new_gcs):
    v, g = _hold_at(make_vehicle, new_gcs, 2.0)
    g.set_mode(19)
    msgs = g.run(2.0, each=lambda: g.manual(z=1000))
    vfr = g.of_type(msgs, "VFR_HUD")[-1]
    assert vfr.climb > 0.2  # m/s up
    assert vfr.throttle == 75  # throttle demand +0.5 -> 75 %
    msgs = g.run(0.5, each=g.manual)
    assert g.of_type(msgs, "VFR_HUD")[-1].throttle == 50


def test_battery_voltage_falls_with_energy_drawn(make_vehicle, new_gcs):
    idle = new_gcs(make_vehicle(initial_depth_m=3.0))
    s0 = idle.of_type(idle.run(1.0), "SYS_STATUS")[-1]
    assert s0.voltage_battery == pytest.approx(14800, abs=30)  # mV
    assert 0 < s0.current_battery < 200  # cA: electronics only
    assert s0.battery_remaining == 100
    v, g = _hold_at(make_vehicle, new_gcs, 3.0, params={"FS_PILOT_INPUT": 0})
    g.set_mode(19)
    msgs = g.run(20.0, each=lambda: (g.manual(z=0, x=1000), g.heartbeat()))
    s1 = g.of_type(msgs, "SYS_STATUS")[-1]
    assert s1.current_battery > 2000  # > 20 A with four thrusters at half and two at full
    assert s1.voltage_battery < s0.voltage_battery - 10
    expected_drop = np.sum(v.sim.power_w) / 14.8 * 0.02  # the sag alone (V)
    assert s0.voltage_battery - s1.voltage_battery >= 1000 * expected_drop - 5


def test_battery_unhealthy_during_boot_refusal(fresh):
    _v, gcs = fresh
    gcs.run(1.9)
    gcs.send(mavlink.MAVLink_command_long_message(1, 1, mavlink.MAV_CMD_REQUEST_MESSAGE, 0,
                                                  mavlink.MAVLINK_MSG_ID_SYS_STATUS, 0, 0, 0, 0, 0, 0))
    first = gcs.of_type(gcs.poll(), "SYS_STATUS")[-1]
    assert not first.onboard_control_sensors_health & mavlink.MAV_SYS_STATUS_SENSOR_BATTERY
    late = gcs.of_type(gcs.run(1.0), "SYS_STATUS")[-1]
    assert late.onboard_control_sensors_health & mavlink.MAV_SYS_STATUS_SENSOR_BATTERY


def test_attitude_matches_the_imu(make_vehicle, new_gcs):
    v = make_vehicle(initial_yaw_rad=0.3)
    g = new_gcs(v)
    g.run(1.0)
    g.send(mavlink.MAVLink_command_long_message(1, 1, mavlink.MAV_CMD_REQUEST_MESSAGE, 0,
                                                mavlink.MAVLINK_MSG_ID_ATTITUDE, 0, 0, 0, 0, 0, 0))
    att = g.of_type(g.poll(), "ATTITUDE")[-1]
    imu = v.sim.sensors.attitude.value
    assert (att.roll, att.pitch, att.yaw) == pytest.approx(imu, abs=1e-6)  # float32 on the wire
    gyro = v.sim.sensors.gyro.value
    assert (att.rollspeed, att.pitchspeed, att.yawspeed) == pytest.approx(gyro, abs=1e-6)
    assert att.yaw == pytest.approx(0.3, abs=0.01)
