"""The plant-variation knobs do what they say, against closed forms: thrust per command,
per-thruster efficiency, the battery the thrusters see, inertia and added mass, drag, net
buoyancy, sensor delay."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from numpy.testing import assert_allclose

from sitl.model import BlueROV2Sim
from sitl.params import EnvParams, SensorParams, ThrusterParams, VehicleParams, effective_vehicle
from sitl.sensors import Sensors
from sitl.thrusters import ThrusterBank, load_t200_table

VP = VehicleParams()


def _steady_thrust(params: ThrusterParams, pwm: float = 1700.0) -> np.ndarray:
    bank = ThrusterBank(params)
    bank.set_pwm([pwm] * 6)
    for _ in range(200):
        bank.advance(0.01)  # 2 s = 40 motor time constants
    return bank.thrust_n


def test_thrust_scale_scales_steady_thrust():
    nominal = _steady_thrust(ThrusterParams())
    assert_allclose(_steady_thrust(ThrusterParams(thrust_scale=1.5)), 1.5 * nominal, rtol=1e-9)
    assert_allclose(_steady_thrust(ThrusterParams(thrust_scale=0.6)), 0.6 * nominal, rtol=1e-9)


def test_per_thruster_efficiency():
    nominal = _steady_thrust(ThrusterParams())
    eff = (1.0, 0.5, 1.0, 1.0, 0.8, 1.0)
    assert_allclose(_steady_thrust(ThrusterParams(efficiency=eff)), nominal * np.array(eff), rtol=1e-9)


def test_the_battery_the_thrusters_see():
    at_12 = _steady_thrust(ThrusterParams(battery_voltage_v=12.0))
    assert_allclose(at_12, load_t200_table(12.0).thrust(np.full(6, 1700.0)), rtol=1e-9)
    assert np.all(at_12 < 0.9 * _steady_thrust(ThrusterParams()))  # a 12 V pack pushes less


def test_effective_vehicle_folds_the_knobs_in():
    assert effective_vehicle(VP) is VP
    vp = effective_vehicle(VehicleParams(inertia_scale=1.3, added_mass_scale=0.7, drag_scale=2.0,
                                         buoyancy_offset_n=5.0))
    assert vp.mass == pytest.approx(1.3 * VP.mass)
    assert_allclose(vp.inertia_kg_m2, 1.3 * np.array(VP.inertia_kg_m2))
    assert_allclose(vp.added_mass, 0.7 * np.array(VP.added_mass))
    assert_allclose(vp.linear_damping, 2.0 * np.array(VP.linear_damping))
    assert_allclose(vp.quadratic_damping, 2.0 * np.array(VP.quadratic_damping))
    assert vp.buoyancy_n == pytest.approx(VP.buoyancy_n + 5.0) and vp.weight_n == VP.weight_n
    assert (vp.inertia_scale, vp.added_mass_scale, vp.drag_scale, vp.buoyancy_offset_n) == (1, 1, 1, 0)


def _heave(vp: VehicleParams, force_n: float, seconds: float) -> float:
    """Heave speed (m/s) after ``seconds`` from rest at 20 m under a body Z force."""
    sim = BlueROV2Sim(vehicle=vp, initial_depth_m=20.0)
    if force_n:
        sim.apply_disturbance([0, 0, force_n, 0, 0, 0], seconds + 1.0)
    sim.step(seconds)
    return float(sim.nu[2])


@pytest.mark.parametrize("ki, ka", [(1.3, 1.0), (0.7, 1.3), (1.0, 0.7)])
def test_inertia_and_added_mass_scale_the_initial_acceleration(ki, ka):
    f_net = 30.0 + VP.weight_n - VP.buoyancy_n  # N, down
    m_eff = ki * VP.mass - ka * VP.added_mass[2]
    a = _heave(VehicleParams(inertia_scale=ki, added_mass_scale=ka), 30.0, 0.02) / 0.02
    assert a == pytest.approx(f_net / m_eff, rel=0.01)  # damping at 1 cm/s is ~0.2 % of it


def _terminal(f_net: float, kd: float) -> float:
    """w solving kd (d1 w + d2 w |w|) = f_net (heave, Fossen's signs), m/s."""
    d1, d2 = -VP.linear_damping[2] * kd, -VP.quadratic_damping[2] * kd
    s = math.copysign(1.0, f_net)
    return s * (-d1 + math.sqrt(d1 * d1 + 4 * d2 * abs(f_net))) / (2 * d2)


@pytest.mark.parametrize("kd", [0.5, 2.0])
def test_drag_scale_sets_the_terminal_speed(kd):
    f_net = 30.0 + VP.weight_n - VP.buoyancy_n
    assert _heave(VehicleParams(drag_scale=kd), 30.0, 10.0) == pytest.approx(_terminal(f_net, kd), rel=0.01)


@pytest.mark.parametrize("offset", [5.0, -5.0])
def test_buoyancy_offset_sets_the_net_buoyancy(offset):
    f_net = VP.weight_n - VP.buoyancy_n - offset  # N, down
    w = _heave(VehicleParams(buoyancy_offset_n=offset), 0.0, 10.0)
    assert w == pytest.approx(_terminal(f_net, 1.0), rel=0.01)
    assert (w < 0) == (offset > -2.0)  # +5 N floats up faster; -5 N (net 3 N heavy) sinks


def test_sensor_delay_delays_every_sensor():
    sp = SensorParams(delay_s=0.05, depth_noise_sigma_m=0.0, pressure_resolution_pa=0.0,
                      attitude_noise_sigma_rad=0.0, yaw_noise_sigma_rad=0.0, yaw_bias_sigma_rad=0.0,
                      gyro_noise_sigma_rad_s=0.0, gyro_bias_sigma_rad_s=0.0, dvl_noise_sigma_m_s=0.0,
                      dvl_dropout_prob=0.0)
    sens = Sensors(sp, EnvParams())
    h = 0.005
    for k in range(201):  # a ramp: depth = t, yaw = 0.1 t, surge = t
        t = k * h
        sens.update(t, [0, 0, t, 0, 0, 0.1 * t], [t, 0, 0, 0, 0, 0.1])
    t_end = 200 * h
    assert sens.depth.t_s == pytest.approx(t_end)  # a publication (10 Hz) falls on 1 s
    # its value: the mean of the conversions since the last one, each of the truth 0.05 s before
    assert sens.depth_taken_s == pytest.approx(t_end - 3.5 / 80.0, abs=h / 2)  # (conversions on 5 ms steps)
    assert sens.depth.value == pytest.approx(sens.depth_taken_s - 0.05, abs=1e-9)
    assert sens.attitude.value[2] == pytest.approx(0.1 * (sens.attitude.t_s - 0.05), abs=1e-12)
    dvl = sens.dvl.value
    assert dvl is not None and dvl[0] == pytest.approx(sens.dvl.t_s - 0.05, abs=1e-12)


def test_knobs_are_validated():
    with pytest.raises(ValueError, match="efficiency"):
        ThrusterParams.from_dict({"efficiency": [1, 1, 1]})
    with pytest.raises(ValueError, match="inertia_scale"):
        VehicleParams.from_dict({"inertia_scale": 0})
    assert dataclasses.replace(SensorParams(), delay_s=0.05).delay_s == 0.05
