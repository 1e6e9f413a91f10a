"""Conformance: the simulator sends what a stock BlueROV2 on ArduSub 4.7 sends (ardusub-facts,
"A stock vehicle has no position"), and with a DVL what positioning adds."""

from __future__ import annotations

from collections import Counter

import numpy as np
import pytest

from gcs.link.codec import mavlink
from sitl.ardusub import ArduSubVehicle
from sitl.model import BlueROV2Sim
from sitl.params import SensorParams

LPN = mavlink.MAVLINK_MSG_ID_LOCAL_POSITION_NED


def _set_interval(g, msg_id, hz):
    return g.command(mavlink.MAV_CMD_SET_MESSAGE_INTERVAL, msg_id, 1e6 / hz).result


def test_stock_by_default():
    assert ArduSubVehicle().positioning is False


def test_no_local_position_ned_even_when_asked(gcs):
    assert _set_interval(gcs, LPN, 50) == mavlink.MAV_RESULT_ACCEPTED  # as ArduSub: accepted ...
    msgs = gcs.run(5.0)
    assert not gcs.of_type(msgs, "LOCAL_POSITION_NED")  # ... and nothing comes
    assert gcs.of_type(msgs, "GLOBAL_POSITION_INT")  # while the rest streams


def test_without_positioning_altitudes_and_position_stay_zero(make_vehicle, new_gcs):
    v = make_vehicle(initial_depth_m=1.0, ekf_origin_s=0.0)  # no origin without positioning, whenever
    g = new_gcs(v)
    msgs, err = [], []
    for _ in range(300):  # 3 s, rising (positively buoyant, disarmed)
        v.advance(0.01)
        new = g.poll()
        msgs += new
        err += [-m.relative_alt / 1000.0 - v.sim.depth_m for m in g.of_type(new, "GLOBAL_POSITION_INT")]
    vfr, gpi = g.of_type(msgs, "VFR_HUD"), g.of_type(msgs, "GLOBAL_POSITION_INT")
    assert vfr and all(m.alt == 0 for m in vfr)
    assert all(m.alt == 0 and m.lat == 0 and m.lon == 0 for m in gpi)
    assert len(err) >= 8 and np.max(np.abs(err)) < 0.01  # relative_alt: the EKF's depth, no lag
    assert not v.ekf_origin_set


def test_with_a_dvl_local_position_arrives_and_updates_at_the_dvl_rate(make_vehicle, new_gcs):
    v = make_vehicle(initial_depth_m=1.0, positioning=True)
    g = new_gcs(v)
    assert _set_interval(g, LPN, 50) == mavlink.MAV_RESULT_ACCEPTED
    g.manual()
    assert g.arm().result == mavlink.MAV_RESULT_ACCEPTED
    g.run(0.5, each=g.manual)
    msgs = g.run(4.0, each=lambda: g.manual(x=300))
    lpn = g.of_type(msgs, "LOCAL_POSITION_NED")
    assert abs(len(lpn) - 200) <= 2  # the stream at the rate asked
    distinct_vx = len({m.vx for m in lpn})
    # ... its velocity changes with each DVL ping: 8 Hz x 4 s = 32, minus the 2 % dropouts
    assert 25 <= distinct_vx <= 33
    assert lpn[-1].x > 0.05  # dead-reckoned forward


def test_imu_messages_up_to_100_hz_and_their_units(make_vehicle, new_gcs):
    v = make_vehicle()  # floating at rest at the surface
    g = new_gcs(v)
    for mid in (mavlink.MAVLINK_MSG_ID_RAW_IMU, mavlink.MAVLINK_MSG_ID_SCALED_IMU2):
        assert _set_interval(g, mid, 100) == mavlink.MAV_RESULT_ACCEPTED
        assert _set_interval(g, mid, 200) == mavlink.MAV_RESULT_DENIED
    g.run(2.0)
    msgs = g.run(2.0)
    c = Counter(m.get_type() for m in msgs)
    assert abs(c["RAW_IMU"] - 200) <= 2 and abs(c["SCALED_IMU2"] - 200) <= 2
    raw = g.of_type(msgs, "RAW_IMU")
    z_mg = np.array([m.zacc for m in raw])
    bias = v.sim.sensors.accel_bias_m_s2
    # at rest: the specific force is -g on body z, -1000 mG (RAW_IMU: -995..-1008 mG in the tlogs)
    assert abs(np.mean(z_mg) - (-9.81 + bias[2]) * 1000 / 9.80665) < 3
    assert abs(np.mean([m.zgyro for m in raw]) - 1000 * v.sim.sensors.gyro_bias_rad_s[2]) < 2
    imu2 = g.of_type(msgs, "SCALED_IMU2")
    assert imu2[0].time_boot_ms > 0 and raw[0].time_usec > 0


def test_bar30_repeats_its_latest_conversion_when_streamed_faster():
    sim = BlueROV2Sim(initial_depth_m=1.0, sensors=SensorParams(depth_rate_hz=10.0))  # the paper's Bar30
    v = ArduSubVehicle(sim, boot_elapsed_s=30.0)
    from conftest import FakeGCS

    g = FakeGCS(v)
    assert _set_interval(g, mavlink.MAVLINK_MSG_ID_SCALED_PRESSURE2, 50) == mavlink.MAV_RESULT_ACCEPTED
    g.run(0.5)
    sp2 = g.of_type(g.run(4.0), "SCALED_PRESSURE2")
    press = [m.press_abs for m in sp2]
    assert abs(len(press) - 200) <= 2
    changes = sum(1 for a, b in zip(press, press[1:], strict=False) if a != b)
    assert changes <= 40  # at most one new value per conversion (10 Hz x 4 s)
    runs = np.diff([0] + [i + 1 for i, (a, b) in enumerate(zip(press, press[1:], strict=False)) if a != b])
    assert np.median(runs) == 5  # 50 Hz / 10 Hz: each conversion sent five times
    # 0.1 mbar steps (the driver's resolution), to float32
    assert np.all(np.abs(np.array(press) * 10 - np.round(np.array(press) * 10)) < 2e-3)


def test_scaled_pressure_carries_the_same_pressure(gcs):
    msgs = gcs.run(2.0)
    sp, sp2 = gcs.of_type(msgs, "SCALED_PRESSURE"), gcs.of_type(msgs, "SCALED_PRESSURE2")
    assert [m.press_abs for m in sp] == [m.press_abs for m in sp2]


def _script(seed: int) -> bytes:
    v = ArduSubVehicle(BlueROV2Sim(seed=seed, initial_depth_m=0.5), seed=seed, positioning=True)
    from conftest import FakeGCS

    g = FakeGCS(v)
    for mid in (mavlink.MAVLINK_MSG_ID_RAW_IMU, LPN, mavlink.MAVLINK_MSG_ID_SCALED_PRESSURE2):
        g.command(mavlink.MAV_CMD_SET_MESSAGE_INTERVAL, mid, 20000)
    out = bytearray()
    for k in range(300):  # 6 s of a fresh boot: the boot phases, the DCM noise, every sensor
        if k % 5 == 0:
            g.manual(x=200, r=100)
        v.advance(0.02)
        out += v.read_outgoing(g.link)
    return bytes(out)


def test_same_seed_same_bytes_and_seeds_differ():
    a, b, c = _script(7), _script(7), _script(8)
    assert a == b
    assert a != c


@pytest.mark.parametrize("flag, attr, expected", [
    ([], "positioning", False), (["--positioning"], "positioning", True),
    ([], "boot_elapsed", 0.0), (["--booted"], "boot_elapsed", 30.0), (["--boot-elapsed", "4"], "boot_elapsed", 4.0),
])
def test_server_flags(flag, attr, expected):
    from sitl.server import build_parser

    assert getattr(build_parser().parse_args(flag), attr) == expected
