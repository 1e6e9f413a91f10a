"""The estimator's telemetry (IMU, EKF, SYS_STATUS from real MAVLink bytes), the Kalman depth
and gyro heading-rate options of the estimator stage, and the sample-synchronous loop."""

import asyncio
import csv
import math

import numpy as np
import pytest

from gcs.clock import WallClock
from gcs.control import YAW, Z
from gcs.control.estimators import GRAVITY_MPS2
from gcs.link import Link
from gcs.link.codec import Codec, mavlink
from gcs.runtime.build import build_estimator
from gcs.runtime.runner import dry_run, dry_run_async
from gcs.runtime.stages import Measurement, euler_yaw_rate
from gcs.vehicle import Attitude, Imu, Sample, Vehicle

from .conftest import PROFILES, Sink

VEH = Codec(1, 1)


def _vehicle():
    link = Link(Sink(), WallClock())
    v = Vehicle(link, link.clock)
    link.feed(VEH.encode(mavlink.MAVLink_heartbeat_message(mavlink.MAV_TYPE_SUBMARINE, 3, 81, 19, 3, 3)))
    return link, v


def test_imu_messages_are_converted_to_si():
    link, v = _vehicle()
    # mG and mrad/s, as ArduPilot sends them
    link.feed(VEH.encode(mavlink.MAVLink_raw_imu_message(2_500_000, 100, -200, -1000, 1000, -500, 250, 0, 0, 0)))
    link.feed(VEH.encode(mavlink.MAVLink_scaled_imu2_message(3000, 0, 0, -1000, 0, 0, 100, 0, 0, 0)))
    raw, s2 = v.tm.imu["raw_imu"], v.tm.imu["scaled_imu2"]
    assert raw.value.f_body_mps2 == pytest.approx((0.1 * GRAVITY_MPS2, -0.2 * GRAVITY_MPS2, -GRAVITY_MPS2))
    assert (raw.value.p_rad_s, raw.value.q_rad_s, raw.value.r_rad_s) == pytest.approx((1.0, -0.5, 0.25))
    assert raw.t_vehicle_s == pytest.approx(2.5)  # time_usec
    assert s2.t_vehicle_s == pytest.approx(3.0) and s2.value.r_rad_s == pytest.approx(0.1)


def test_ekf_report_and_sys_status_health_are_typed():
    link, v = _vehicle()
    link.feed(VEH.encode(mavlink.MAVLink_ekf_status_report_message(0xA7, 0.1, 0.0, 0.02, 0.3, 0.0)))
    ahrs = mavlink.MAV_SYS_STATUS_AHRS
    link.feed(VEH.encode(mavlink.MAVLink_sys_status_message(ahrs | 1, ahrs | 1, 1, 150, 15800, -1, -1,
                                                            0, 0, 0, 0, 0, 0, 0, 0, 0)))
    e = v.tm.ekf.value
    assert e.flags == 0xA7 and e.missing == () and e.compass_variance == pytest.approx(0.3)
    assert v.tm.health.value.ahrs_unhealthy and not v.tm.health.value.unhealthy(1)
    assert v.tm.battery.value.voltage_v == pytest.approx(15.8)


def _meas(t, depth=None, att=None, imu=None):
    return Measurement(t, depth, att, None, False, 0.0, 0.0, imu)


def test_gyro_heading_rate_is_the_euler_rate_of_the_body_rates(paper_profile):
    prof = paper_profile("tuned-smcft-50hz.yaml", estimator={"yaw_rate": "gyro"})
    est = build_estimator(prof)
    att = Attitude(0.2, -0.1, 1.0, 0.05, 0.3, 0.4)
    out = est.update(_meas(1.0, att=Sample(att, 1.0, 1.0)))
    expected = (0.3 * math.sin(0.2) + 0.4 * math.cos(0.2)) / math.cos(-0.1)
    assert out.eta_dot[YAW] == pytest.approx(expected) == pytest.approx(euler_yaw_rate(att))


def test_kalman_stage_fuses_imu_and_delayed_depth(paper_profile):
    # sinking at a constant 0.5 m/s^2 from rest; readings 40 ms old (the Bar30 default delay)
    prof = paper_profile("tuned-smcft-50hz.yaml", estimator={"depth": "kalman", "imu": "scaled_imu2"},
                         mission={"depth_source": "scaled_pressure2"})
    est = build_estimator(prof)
    a_true, delay = 0.5, 0.04
    level = Attitude(0.0, 0.0, 0.0, 0.0, 0.0, 0.0)
    out = None
    for k in range(301):  # 100 Hz IMU, 10 Hz depth, 3 s
        t = k * 0.01
        imu = Sample(Imu(0.0, 0.0, a_true - GRAVITY_MPS2, 0.0, 0.0, 0.0), t, t)
        depth = None
        if k % 10 == 0 and t >= delay:
            depth = Sample(1.0 + 0.5 * a_true * (t - delay) ** 2, t, t)
        out = est.update(_meas(t, depth=depth, att=Sample(level, t, t), imu=imu))
    assert out.depth is not None
    assert out.eta[Z] == pytest.approx(1.0 + 0.5 * a_true * 9.0, abs=2e-3)
    assert out.eta_dot[Z] == pytest.approx(a_true * 3.0, abs=5e-3)


@pytest.mark.parametrize("depth_est", ["kalman", "differentiator"])
def test_absorbing_ahead_of_the_step_gives_the_step_the_same_estimate(paper_profile, depth_est):
    """Estimator.absorb takes a depth (and IMU) sample in ahead of the step: the step then
    gives what it gives when it takes the sample in itself."""
    prof = paper_profile("tuned-smcft-50hz.yaml", estimator={"depth": depth_est, "imu": "scaled_imu2"},
                         mission={"depth_source": "scaled_pressure2"})
    ahead, inline = build_estimator(prof), build_estimator(prof)
    level = Attitude(0.0, 0.0, 0.0, 0.0, 0.0, 0.0)
    depth = imu = None
    for k in range(120):  # steps at 50 Hz (IMU and attitude), a depth reading between steps at 20 Hz
        t = k * 0.01
        if k % 5 == 0:  # the newest reading stays in the measurement, as the telemetry stage keeps it
            depth = Sample(1.0 + 0.15 * t * t, t, t)
        if k % 2:
            ahead.absorb(_meas(t, depth=depth, imu=imu))  # between steps: only the depth is new
            continue
        imu = Sample(Imu(0.0, 0.0, 0.3 - GRAVITY_MPS2, 0.0, 0.0, 0.0), t, t)
        m = _meas(t, depth=depth, att=Sample(level, t, t), imu=imu)
        a, b = ahead.update(m), inline.update(m)
        # (the filter's correct-then-predict against predict-then-correct: the same up to rounding;
        # a second correction of the same reading would be off by millimetres)
        assert a.eta == pytest.approx(b.eta, abs=1e-12), k
        assert a.eta_dot == pytest.approx(b.eta_dot, abs=1e-12), k
    assert a.eta[Z] > 1.0  # (the depth was taken in at all)


def test_the_sample_loop_takes_the_depth_in_before_the_next_attitude(paper_profile, tmp_path):
    """After each read, the estimator has taken in the newest depth: the depth and IMU that
    follow an ATTITUDE are fused between steps, not on the next command's path."""
    prof = paper_profile("tuned-smcft-50hz.yaml", mission={"duration_s": 2.0}, controller={"t_b_s": 1.0})
    lag = []

    def on_mission(m):
        tr = m.session.link.transport
        deliver = tr.deliver

        def traced():
            deliver()
            d = m.vehicle.depth(m.profile.mission.depth_source)
            if m.last is not None and d is not None and m.clock.now() - m.t_start < 1.9:  # (the loop runs)
                lag.append(d.t_rx != m.stages.estimator._depth_seen)

        tr.deliver = traced

    res = asyncio.run(dry_run_async(prof, out_dir=tmp_path, on_mission=on_mission))
    assert res.reason == "mission complete" and len(lag) > 100
    assert not any(lag)


def _rows(run_dir):
    return list(csv.DictReader((run_dir / "telemetry.csv").read_text().splitlines()))


def test_the_default_profile_logs_no_filter_state_and_a_fixed_trigger(paper_profile, tmp_path):
    # the paper's profile leaves estimator and loop.trigger at the app's defaults (differentiator,
    # fixed); the tuned profile now sets kalman and sample itself
    prof = paper_profile("paper-smcft-tb5.yaml", mission={"duration_s": 2.0}, controller={"t_b_s": 1.0})
    assert "estimator" not in (PROFILES / "paper-smcft-tb5.yaml").read_text()  # the premise
    res = dry_run(prof, out_dir=tmp_path)
    rows = _rows(res.run_dir)
    assert {r["trigger"] for r in rows} == {"fixed"}
    assert {r["depth_est_m"] for r in rows} == {""}


def test_kalman_state_is_logged_per_step(paper_profile, tmp_path):
    # a depth source stamped with no reading delay (the EKF's baro depth, as local_position_ned
    # was when the tuned profile used it), so the estimate should sit on the reading. The
    # profile's Bar30 readings are 40 ms old and the filter deliberately leads them by
    # rate x delay: ~5 cm in this t_b = 1 s dive at ~1 m/s.
    prof = paper_profile("tuned-smcft-50hz.yaml", mission={"duration_s": 3.0, "depth_source": "global_position_int"},
                         controller={"t_b_s": 1.0},
                         # the estimator's default weights (the profile's weigh a Bar30 value
                         # less, for ArduPilot SITL's +-4 mm), which sit on a clean reading
                         estimator={"depth": "kalman", "accel_noise": 0.5, "depth_noise_m": 0.003})
    res = dry_run(prof, out_dir=tmp_path)
    assert res.reason == "mission complete"
    rows = _rows(res.run_dir)
    est = np.array([float(r["depth_est_m"]) for r in rows])
    meas = np.array([float(r["depth_m"]) for r in rows])
    var = np.array([float(r["depth_var_m2"]) for r in rows])
    assert np.all(var > 0) and np.abs(est - meas).max() < 0.02
    assert float(rows[-1]["depth_rate_est_mps"]) == pytest.approx(float(rows[-1]["depth_rate_mps"]))


def test_the_sample_loop_steps_on_attitude_and_falls_back_when_it_stops(paper_profile, tmp_path, monkeypatch):
    from gcs.runtime.streams import RateDefence

    monkeypatch.setattr(RateDefence, "tick", lambda self, now_s: None)  # the stream guard would ask for it back
    prof = paper_profile("tuned-smcft-50hz.yaml", mission={"duration_s": 4.0}, controller={"t_b_s": 1.0},
                         loop={"trigger": "sample"})
    stopped = {}

    def stop_attitude(rec):  # at 2 s ask the vehicle to stop sending ATTITUDE (interval -1)
        if rec.t_s >= 2.0 and not stopped:
            m = holder["m"]
            m.vehicle.link.send(mavlink.MAVLink_command_long_message(
                1, 1, mavlink.MAV_CMD_SET_MESSAGE_INTERVAL, 0, mavlink.MAVLINK_MSG_ID_ATTITUDE, -1, 0, 0, 0, 0, 0))
            stopped["t"] = rec.t_s

    holder = {}

    def on_mission(m):
        holder["m"] = m
        m.observers.append(stop_attitude)

    res = asyncio.run(dry_run_async(prof, out_dir=tmp_path, on_mission=on_mission))
    rows = _rows(res.run_dir)
    t = np.array([float(r["t_s"]) for r in rows])
    trig = [r["trigger"] for r in rows]
    before = [k for k in range(len(rows)) if t[k] < 1.9]
    assert {trig[k] for k in before} == {"sample"}
    dt = np.diff(t[before])
    assert np.median(dt) == pytest.approx(0.02, abs=1e-6)  # ATTITUDE asked for at the loop rate
    late = [k for k in range(len(rows)) if t[k] > 2.5]
    assert late and {trig[k] for k in late} == {"watchdog"}
    assert np.diff(t[late]).max() == pytest.approx(0.02, abs=1e-3)  # the fixed schedule
    assert any(r["safety"] != "ok" for r in rows if float(r["t_s"]) > 2.5)  # the stale-attitude safety


def test_the_measured_mask_follows_each_axis_as_it_comes_and_goes(paper_profile):
    prof = paper_profile("tuned-smcft-50hz.yaml", estimator={"depth": "differentiator", "yaw_rate": "differentiator"})
    est = build_estimator(prof)
    nan = math.nan
    steps = [(None, None), (None, Attitude(0.1, 0.2, nan, 0, 0, 0)), (0.5, Attitude(0.1, 0.2, 0.3, 0, 0, 0)),
             (0.6, Attitude(0.1, math.inf, 0.3, 0, 0, 0)), (0.7, None), (0.8, Attitude(0.1, 0.2, 0.4, 0, 0, 0))]
    expect = [[False] * 6, [False, False, False, True, True, False], [False, False, True, True, True, True],
              [False, False, True, True, False, True], [False, False, True, True, False, True],
              [False, False, True, True, True, True]]
    outs = []
    for k, ((depth, att), want) in enumerate(zip(steps, expect, strict=True)):
        t = 0.1 * (k + 1)
        out = est.update(_meas(t, depth=None if depth is None else Sample(depth, t, t),
                               att=None if att is None else Sample(att, t, t)))
        assert out.measured.tolist() == want
        assert out.measured.dtype == bool
        assert {type(v) for v in out.eta + out.eta_dot} == {float}  # the stages pass plain floats
        assert all(out.eta[i] == 0.0 for i in range(6) if not want[i])
        outs.append(out)
    assert outs[3].eta[Z] == 0.6 and outs[5].eta[3:] == [0.1, 0.2, 0.4]
    outs[-1].measured[:] = False  # each estimate has its own arrays
    assert outs[-2].measured.tolist() == expect[-2]
