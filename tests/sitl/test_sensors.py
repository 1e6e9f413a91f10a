"""Sensor rates, noise and seeding; parameter validation."""

from __future__ import annotations

import math

import numpy as np
import pytest
from numpy.testing import assert_allclose

from sitl.model import BlueROV2Sim
from sitl.params import GRAVITY_M_S2, EnvParams, SensorParams, ThrusterParams, VehicleParams
from sitl.sensors import Sample, Sensors


def _collect(sim: BlueROV2Sim, seconds: float, dt: float):
    depth = {sim.sensors.depth.t_s: sim.sensors.depth}
    imu = {sim.sensors.attitude.t_s: sim.sensors.attitude}
    for _ in range(int(round(seconds / dt))):
        sim.step(dt)
        depth[sim.sensors.depth.t_s] = sim.sensors.depth
        imu[sim.sensors.attitude.t_s] = sim.sensors.attitude
    return depth, imu


@pytest.mark.parametrize("dt", [0.0025, 0.01])
def test_depth_at_10_hz_and_imu_at_100_hz(dt):
    sim = BlueROV2Sim(initial_depth_m=0.5, sensors=SensorParams(depth_rate_hz=10.0))  # the paper's Bar30
    depth, imu = _collect(sim, 2.0, dt)
    assert_allclose(np.diff(sorted(depth)), 0.1, atol=1e-9)
    assert_allclose(np.diff(sorted(imu)), 0.01, atol=1e-9)
    assert len(depth) == 21 and len(imu) == 201  # t = 0 .. 2 s inclusive
    assert sim.sensors.gyro.t_s == sim.sensors.attitude.t_s


def test_initial_samples_exist_at_time_zero():
    sim = BlueROV2Sim(initial_depth_m=0.7)
    assert isinstance(sim.sensors.depth, Sample)
    assert sim.sensors.depth.t_s == 0.0
    assert abs(sim.sensors.depth.value - 0.7) < 0.01
    assert sim.sensors.attitude.t_s == 0.0 and sim.sensors.gyro.t_s == 0.0


def test_depth_noise_statistics_and_quantisation():
    sp = SensorParams(depth_noise_sigma_m=0.005, pressure_resolution_pa=20.0, depth_rate_hz=10.0)
    env = EnvParams(water_density_kg_m3=1025.0, surface_pressure_pa=100000.0)
    sens = Sensors(sp, env, np.random.default_rng(5), np.random.default_rng(6))
    eta, nu = [0, 0, 0.5003, 0, 0, 0], [0.0] * 6
    d, p = [], []
    for k in range(1, 8001):
        sens.update(k * 0.1, eta, nu)
        d.append(sens.depth.value)
        p.append(sens.pressure_pa.value)
    d, p = np.array(d), np.array(p)
    steps = (p - 100000.0) / 20.0  # 0.2 mbar steps of the pressure
    assert_allclose(steps, np.round(steps), atol=1e-6)
    assert abs(np.mean(d) - 0.5003) < 4 * 0.005 / math.sqrt(len(d))
    # white noise plus uniform quantisation error (20 Pa = 1.99 mm of sea water)
    q_m = 20.0 / (1025.0 * GRAVITY_M_S2)
    assert_allclose(np.std(d), math.sqrt(0.005**2 + q_m**2 / 12), rtol=0.05)
    assert_allclose(p, 100000.0 + 1025.0 * GRAVITY_M_S2 * d, rtol=1e-12)
    assert abs(np.corrcoef(d[:-1], d[1:])[0, 1]) < 0.05  # white


def test_pressure_is_absolute_and_depth_clips_at_surface():
    sp = SensorParams(depth_noise_sigma_m=0.0, pressure_resolution_pa=0.0)
    sens = Sensors(sp, EnvParams(), np.random.default_rng(0), np.random.default_rng(0))
    sens.update(0.0, [0, 0, -0.004, 0, 0, 0], [0.0] * 6)
    assert sens.depth.value == 0.0
    assert_allclose(sens.pressure_pa.value, 101325.0)
    sens.update(0.1, [0, 0, 2.0, 0, 0, 0], [0.0] * 6)
    assert_allclose(sens.pressure_pa.value, 101325.0 + 1000.0 * GRAVITY_M_S2 * 2.0, rtol=1e-12)


def test_attitude_yaw_wrapped_and_noise_sized():
    sp = SensorParams(attitude_noise_sigma_rad=0.01, yaw_noise_sigma_rad=0.01, yaw_bias_sigma_rad=0.0,
                      gyro_noise_sigma_rad_s=0.02, gyro_bias_sigma_rad_s=0.0)
    sens = Sensors(sp, EnvParams(), np.random.default_rng(1), np.random.default_rng(2))
    att, gyr = [], []
    for k in range(4000):
        sens.update(k * 0.01, [0, 0, 1, 0.1, -0.05, math.pi - 0.001], [0, 0, 0, 0.2, 0.0, -0.3])
        att.append(sens.attitude.value)
        gyr.append(sens.gyro.value)
    att, gyr = np.array(att), np.array(gyr)
    assert np.all(att[:, 2] <= math.pi) and np.all(att[:, 2] > -math.pi)
    assert np.any(att[:, 2] < 0)  # noise carries yaw across +-pi
    assert_allclose(np.std(att[:, 0]), 0.01, rtol=0.06)
    assert_allclose(np.mean(att[:, :2], axis=0), [0.1, -0.05], atol=0.001)
    assert_allclose(np.std(gyr, axis=0), 0.02, rtol=0.06)
    assert_allclose(np.mean(gyr, axis=0), [0.2, 0.0, -0.3], atol=0.002)


def _run(seed: int):
    env = EnvParams(current_gm_sigma_m_s=(0.05, 0.05, 0.0))
    sim = BlueROV2Sim(env=env, seed=seed, initial_depth_m=0.5)
    out = []
    for _ in range(100):
        sim.step(0.02)
        out.append((sim.sensors.depth.value, *sim.sensors.attitude.value, *sim.eta))
    return np.array(out)


def test_seeded_runs_identical_and_seeds_differ():
    a, b, c = _run(3), _run(3), _run(4)
    assert np.array_equal(a, b)
    assert not np.array_equal(a, c)
    assert np.max(np.abs(a[:, 4] - c[:, 4])) > 1e-4  # the current moved them apart (x north)


# --- parameter validation -------------------------------------------------------------

def test_from_dict_negative_mass_names_the_path():
    with pytest.raises(ValueError, match=r"^sim\.vehicle\.mass: expected a positive number, got -3$"):
        VehicleParams.from_dict({"mass": -3}, path="sim.vehicle")


def test_from_dict_unknown_key_names_the_path():
    with pytest.raises(ValueError, match=r"^sim\.env\.densty: unknown key \(expected one of: .*water_density_kg_m3"):
        EnvParams.from_dict({"densty": 1000}, path="sim.env")


@pytest.mark.parametrize(
    "cls, d, match",
    [
        (VehicleParams, {"r_g_m": [0, 0]}, r"^v\.r_g_m: expected a sequence of 3 numbers"),
        (VehicleParams, {"linear_damping": [4, 6, 5, 0, 0, 0]},
         r"^v\.linear_damping\[0\]: expected a non-positive number"),
        (VehicleParams, {"mass": True}, r"^v\.mass: expected a positive number, got true$"),
        (VehicleParams, {"added_mass_coriolis_scale": 2},
         r"^v\.added_mass_coriolis_scale: expected a number in \[0, 1\], got 2$"),
        (EnvParams, {"floor_depth_m": -1}, r"^v\.floor_depth_m: expected a positive number or null, got -1$"),
        (SensorParams, {"imu_rate_hz": "fast"}, r"^v\.imu_rate_hz: expected a positive number"),
        (ThrusterParams, {"positions_m": [[0, 0, 0]] * 5}, r"^v\.positions_m: expected 6 positions"),
        (ThrusterParams, {"directions": [[0, 0, 0]] * 6}, r"^v\.directions\[0\]: expected a non-zero vector"),
    ],
)
def test_from_dict_bad_values(cls, d, match):
    with pytest.raises(ValueError, match=match):
        cls.from_dict(d, path="v")


def test_from_dict_overrides_and_keeps_defaults():
    vp = VehicleParams.from_dict({"mass": 13.5, "inertia_kg_m2": [0.26, 0.23, 0.37]})
    assert vp.mass == 13.5 and vp.inertia_kg_m2 == (0.26, 0.23, 0.37)
    assert vp.weight_n == VehicleParams().weight_n
    env = EnvParams.from_dict({"floor_depth_m": None, "current_ned_m_s": [0.1, 0, 0]})
    assert env.floor_depth_m is None and env.current_ned_m_s == (0.1, 0.0, 0.0)
    with pytest.raises(ValueError, match=r"^<root>: expected a mapping"):
        SensorParams.from_dict([1, 2])
