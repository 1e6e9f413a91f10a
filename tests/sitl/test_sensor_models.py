"""The sensor models against closed forms: the accelerometer's specific force, the yaw bias's
Gauss-Markov statistics, the DVL's noise and dropouts, the Bar30's conversion and publication rates, and the
EKF depth (no lag on a steady climb, the Bar30's noise filtered)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from numpy.testing import assert_allclose

from sitl.ardusub import ArduSubVehicle
from sitl.model import BlueROV2Sim
from sitl.params import GRAVITY_M_S2, EnvParams, SensorParams
from sitl.sensors import Sensors

G = GRAVITY_M_S2
_QUIET = {"accel_noise_sigma_m_s2": 0.0, "accel_bias_sigma_m_s2": 0.0}


def _accel(eta, nu, seconds=1.0, **kw):
    sens = Sensors(SensorParams(**{**_QUIET, **kw}), EnvParams(), rng_imu=np.random.default_rng(4))
    out = []
    for k in range(int(seconds * 200) + 1):
        sens.update(k * 0.005, eta, nu)
        out.append(sens.accel.value)
    return np.array(out[5:]), sens


@pytest.mark.parametrize("phi, theta", [(0.0, 0.0), (0.0, 0.2), (-0.3, 0.1)])
def test_specific_force_at_rest_is_minus_gravity_in_the_body_frame(phi, theta):
    f, _ = _accel([0, 0, 1, phi, theta, 0.5], [0.0] * 6)
    expected = G * np.array([math.sin(theta), -math.sin(phi) * math.cos(theta), -math.cos(phi) * math.cos(theta)])
    assert_allclose(f, np.tile(expected, (len(f), 1)), atol=1e-12)


def test_specific_force_in_a_steady_turn_has_the_centripetal_term():
    u, r = 0.5, 0.3  # m/s forward, rad/s yaw rate: a = omega x v = (0, r u, 0)
    f, _ = _accel([0, 0, 1, 0, 0, 0], [u, 0, 0, 0, 0, r])
    assert_allclose(f[-1], [0.0, r * u, -G], atol=1e-12)


def test_accelerometer_bias_and_noise():
    sp = {"accel_noise_sigma_m_s2": 0.02, "accel_bias_sigma_m_s2": 0.03}
    f, sens = _accel([0, 0, 1, 0, 0, 0], [0.0] * 6, seconds=40.0, **sp)
    bias = np.array(sens.accel_bias_m_s2)
    f = f[::2]  # one per IMU sample (100 Hz)
    assert_allclose(f.mean(axis=0), [0, 0, -G] + bias, atol=4 * 0.02 / math.sqrt(len(f)))
    assert_allclose(f.std(axis=0), 0.02, rtol=0.06)
    assert np.any(np.abs(bias) > 1e-4)  # drawn, per seed


def test_yaw_bias_is_gauss_markov():
    sp = SensorParams(yaw_noise_sigma_rad=0.0, attitude_noise_sigma_rad=0.0, yaw_bias_sigma_rad=0.01,
                      yaw_bias_time_constant_s=0.5)
    sens = Sensors(sp, EnvParams(), rng_imu=np.random.default_rng(11))
    yaw = []
    for k in range(40000):  # 400 s at 100 Hz: 800 time constants
        sens.update(k * 0.01, [0, 0, 1, 0, 0, 0], [0.0] * 6)
        yaw.append(sens.attitude.value[2])
    b = np.array(yaw)
    assert abs(b.std() - 0.01) < 0.1 * 0.01  # stationary sigma
    lag = 50  # 0.5 s = one time constant: correlation e^-1
    assert np.corrcoef(b[:-lag], b[lag:])[0, 1] == pytest.approx(math.exp(-1.0), abs=0.06)


def test_dvl_noise_and_dropouts():
    sens = Sensors(SensorParams(dvl_rate_hz=10.0), EnvParams(), rng_dvl=np.random.default_rng(3))
    pings, seen = [], set()
    for k in range(200 * 1000):  # 1000 s at the 200 Hz physics rate: 10000 pings
        sens.update(k * 0.005, [0, 0, 1, 0, 0, 0], [0.3, -0.1, 0.0, 0, 0, 0])
        s = sens.dvl
        if s.t_s not in seen:
            seen.add(s.t_s)
            pings.append(s.value)
    assert len(pings) == pytest.approx(10000, abs=1)
    lost = sum(p is None for p in pings) / len(pings)
    assert abs(lost - 0.02) < 4 * math.sqrt(0.02 * 0.98 / len(pings))
    v = np.array([p for p in pings if p is not None])
    assert_allclose(v.mean(axis=0), [0.3, -0.1, 0.0], atol=4 * 0.005 / math.sqrt(len(v)))
    assert_allclose(v.std(axis=0), 0.005, rtol=0.05)


def test_bar30_publishes_at_10_hz_the_mean_of_its_80_hz_conversions():
    """ArduSub's 10 Hz barometer.update() publishes the mean of the driver's conversions since
    the last call: on a depth ramp without noise each value is the ramp at the mean of its
    eight conversion times (t - 3.5/80 s), and 10 new values come a second."""
    sp = SensorParams(depth_noise_sigma_m=0.0, pressure_resolution_pa=0.0)
    sens = Sensors(sp, EnvParams())
    speed = 0.2  # m/s down
    seen = {}
    for k in range(801):  # 0..2 s at 400 Hz
        t = k * 0.0025
        sens.update(t, [0, 0, 1.0 + speed * t, 0, 0, 0], [0.0] * 6)
        seen[sens.depth.t_s] = sens.depth.value
    times = sorted(seen)
    assert_allclose(np.diff(times), 0.1, atol=1e-9)
    assert len(times) == 21 and times[0] == 0.0  # the first: the one conversion at t = 0
    for t in times[1:]:
        assert seen[t] == pytest.approx(1.0 + speed * (t - 3.5 / 80.0), abs=1e-9)


def test_bar30_noise_of_a_published_value_is_the_conversions_over_sqrt_8():
    sp = SensorParams(depth_noise_sigma_m=0.004, pressure_resolution_pa=0.0)
    sens = Sensors(sp, EnvParams(), np.random.default_rng(3))
    d = []
    for k in range(1, 20001):  # 50 s at 400 Hz: 500 publications
        sens.update(k * 0.0025, [0, 0, 1.0, 0, 0, 0], [0.0] * 6)
        if k % 40 == 0:
            d.append(sens.depth.value)
    assert np.std(d) == pytest.approx(0.004 / math.sqrt(8.0), rel=0.1)


def test_a_conversion_rate_at_the_publication_rate_publishes_each_conversion():
    """``depth_rate_hz: 10`` (the paper's Bar30) means what it says: 10 conversions a second,
    each published once, unaveraged."""
    sp = SensorParams(depth_rate_hz=10.0, depth_noise_sigma_m=0.005, pressure_resolution_pa=0.0)
    a = Sensors(sp, EnvParams(), np.random.default_rng(7))
    noise = np.random.default_rng(7).standard_normal((256, 1)).tolist()  # _Normals' first block
    for k in range(5):
        a.update(k * 0.1, [0, 0, 1.0, 0, 0, 0], [0.0] * 6)
        assert a.depth.value == pytest.approx(1.0 + 0.005 * noise[-1 - k][0], abs=1e-12)


def test_ekf_depth_follows_a_climb_without_lag_and_filters_the_bar30():
    v = ArduSubVehicle(BlueROV2Sim(initial_depth_m=10.0, seed=2), seed=2, boot_elapsed_s=30.0)
    v.advance(3.0)  # rising at its terminal speed (positively buoyant, disarmed)
    ekf, bar, truth, times, taken = [], [], [], [], []
    for _ in range(500):
        v.advance(0.01)
        ekf.append(v.depth_estimate_m())
        bar.append(v.sim.sensors.depth.value)
        truth.append(v.sim.depth_m)
        times.append(v.sim.time_s)
        taken.append(v.sim.sensors.depth_taken_s)
    ekf_err, bar_err = np.array(ekf) - truth, np.array(bar) - truth
    climb = (truth[-1] - truth[0]) / 4.99
    assert climb < -0.15  # m/s: a real climb
    # ArduSub's 9800 Pa/m against the sim's 9810 reads 0.1 % deep; no lag: the error of a
    # first-order lag of 0.5 s would be -0.5 * climb > 7 cm
    scale_err = np.array(truth) * (9810.0 / 9800.0 - 1.0)
    # a -1.5 mm bias remains, the same with the Bar30 published at 80 Hz (-1.49 mm) as at
    # ArduSub's 10 Hz (-1.53 mm): not the reading's age (0.04-0.1 s x 0.17 m/s = 7-17 mm
    # uncorrected), which the EKF carries forward with the vertical speed
    assert abs(np.mean(ekf_err - scale_err)) < 2.0e-3
    assert np.std(ekf_err - scale_err) < 0.5 * np.std(bar_err - scale_err)
    # the Bar30's 2 mm per conversion, 8 conversions a published value: each new value
    # against the truth at the mean time of its conversions
    new = np.flatnonzero(np.diff(bar) != 0) + 1
    at = np.interp(np.array(taken)[new], times, truth)
    published_err = np.array(bar)[new] - at - at * (9810.0 / 9800.0 - 1.0)
    assert np.std(published_err) == pytest.approx(0.002 / math.sqrt(8.0), rel=0.3)
