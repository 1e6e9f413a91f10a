"""ArduSub mixing, the T200 tables, the motor lag and the thruster geometry."""

from __future__ import annotations

import csv
import math
from pathlib import Path

import numpy as np
import pytest
from numpy.testing import assert_allclose

from sitl.params import ThrusterParams
from sitl.thrusters import (
    MIX_FACTORS,
    ThrusterBank,
    allocation_matrix,
    ardusub_mix,
    load_t200_table,
    outputs_to_pwm,
    pwm_to_outputs,
)

DATA = Path(__file__).resolve().parents[2] / "gcs" / "data"  # the one copy, shared with the app
DEMANDS = ["roll", "pitch", "yaw", "throttle", "forward", "lateral"]


def _csv(name):
    with open(DATA / name, newline="") as fh:
        rows = list(csv.DictReader(fh))
    return (np.array([float(r["pwm_us"]) for r in rows]),
            np.array([float(r["force_kgf"]) for r in rows]),
            np.array([float(r["power_w"]) for r in rows]))


def _wrench_for(demand: str, value: float = 1.0) -> np.ndarray:
    bank = ThrusterBank(ThrusterParams(time_constant_s=0.0))
    kw = dict.fromkeys(DEMANDS, 0.0)
    kw[demand] = value
    bank.set_pwm(outputs_to_pwm(ardusub_mix(**kw)))
    bank.advance(0.0025)
    return np.array(bank.wrench())


def test_mix_columns_are_ardusub_factors():
    expected = {
        "roll": [0, 0, 0, 0, 1, -1],
        "pitch": [0, 0, 0, 0, 0, 0],
        "yaw": [1, -1, -1, 1, 0, 0],
        "throttle": [0, 0, 0, 0, -1, -1],
        "forward": [-1, -1, 1, 1, 0, 0],
        "lateral": [1, -1, 1, -1, 0, 0],
    }
    for d, col in expected.items():
        kw = dict.fromkeys(DEMANDS, 0.0)
        kw[d] = 0.5
        assert_allclose(ardusub_mix(**kw), 0.5 * np.array(col), atol=0.0, err_msg=d)
    assert MIX_FACTORS.shape == (6, 6)


def test_mix_clamps_each_output():
    out = ardusub_mix(roll=1.0, pitch=0.0, yaw=0.0, throttle=1.0, forward=1.0, lateral=1.0)
    assert_allclose(out, [0, -1, 1, 0, 0, -1])  # M6 = -1 - 1 clamped, M5 = 1 - 1
    assert np.all(np.abs(out) <= 1.0)


def test_outputs_to_pwm_and_back():
    assert_allclose(outputs_to_pwm([-1, -0.5, 0, 0.25, 1, 2]), [1100, 1300, 1500, 1600, 1900, 1900])
    assert_allclose(pwm_to_outputs([1100, 1300, 1500, 1600, 1900, 2000]), [-1, -0.5, 0, 0.25, 1, 1])


def test_throttle_up_gives_only_upward_force():
    w = _wrench_for("throttle")
    assert w[2] < -50.0  # two T200s in reverse, about -2 * 3.4 kgf
    assert_allclose(w[[0, 1, 3, 4, 5]], 0.0, atol=1e-12)


def test_yaw_gives_positive_n_with_bounded_leakage():
    w = _wrench_for("yaw")
    assert w[5] > 10.0
    assert_allclose(w[[2, 3, 4]], 0.0, atol=1e-12)
    # front/rear arms differ (0.14 vs 0.15 m) and reverse thrust is weaker: leakage stays tiny
    assert np.all(np.abs(w[:2]) < 0.01 * w[5] / 0.1)


def test_forward_and_lateral_give_pure_translation():
    fx = _wrench_for("forward")
    assert fx[0] > 50.0
    assert_allclose(fx[1:], 0.0, atol=1e-9)
    fy = _wrench_for("lateral")
    assert fy[1] > 50.0
    assert_allclose(fy[[0, 2, 3, 4]], 0.0, atol=1e-9)
    # yaw leakage of lateral: the front/rear arm asymmetry (0.15 - 0.14 m) times the force
    assert abs(fy[5]) < 0.011 * fy[1]


def test_roll_gives_positive_k_with_bounded_heave_leakage():
    w = _wrench_for("roll")
    assert w[3] > 5.0
    assert_allclose(w[[0, 1, 4, 5]], 0.0, atol=1e-12)
    table = load_t200_table(14.8)
    fwd, rev = float(table.thrust(1900)), -float(table.thrust(1100))
    # M5 forward-thrusts down, M6 reverse-thrusts up: net heave is their difference
    assert_allclose(w[2], fwd - rev, rtol=1e-12)
    assert abs(w[2]) < 0.3 * fwd


def test_positive_output_directions_agree_with_factors():
    b = allocation_matrix(ThrusterParams())
    # map factor columns (roll, yaw, forward, lateral, throttle) to wrench rows (K, N, X, Y, -Z)
    for col, row, sign in ((0, 3, 1), (2, 5, 1), (4, 0, 1), (5, 1, 1), (3, 2, -1)):
        for i in range(6):
            f = MIX_FACTORS[i, col]
            if f != 0:
                assert np.sign(sign * b[row, i]) == np.sign(f), (i, col)


@pytest.mark.parametrize("voltage", [12.0, 16.0])
def test_table_matches_csv_at_the_measured_voltages(voltage):
    pwm, kgf, power = _csv(f"t200-{int(voltage)}v.csv")
    t = load_t200_table(voltage)
    assert_allclose(t.thrust(pwm), kgf * 9.81, rtol=1e-12)
    assert_allclose(t.power(pwm), power, rtol=1e-12)


def test_full_pwm_thrust_after_lag_equals_table_at_14v8():
    _, k12, p12 = _csv("t200-12v.csv")
    _, k16, p16 = _csv("t200-16v.csv")
    a = (14.8 - 12.0) / 4.0
    expected_n = ((1 - a) * k12[-1] + a * k16[-1]) * 9.81  # row 1900 us
    bank = ThrusterBank(ThrusterParams(battery_voltage_v=14.8, time_constant_s=0.05))
    bank.set_pwm([1900] * 6)
    for _ in range(400):  # 1 s = 20 time constants
        bank.advance(0.0025)
    assert_allclose(bank.thrust_n, expected_n, rtol=1e-8)
    assert_allclose(expected_n, 47.0, rtol=0.01)  # ~4.8 kgf at 14.8 V
    assert_allclose(bank.power_w, (1 - a) * p12[-1] + a * p16[-1], rtol=1e-12)


def test_motor_lag_is_first_order():
    tc = 0.05
    bank = ThrusterBank(ThrusterParams(time_constant_s=tc))
    bank.set_pwm([1700, 1300, 1900, 1100, 1600, 1400])
    target = load_t200_table(14.8).thrust(bank.pwm_us)
    h = 0.0025
    for k in range(1, 41):
        bank.advance(h)
        if k in (4, 20, 40):
            assert_allclose(bank.thrust_n, target * (1 - math.exp(-k * h / tc)), rtol=1e-12)


def test_dead_band_and_reverse_ratio():
    t = load_t200_table(14.8)
    assert_allclose(t.thrust([1480, 1500, 1520]), 0.0, atol=0.0)
    assert_allclose(t.power(1500), 0.0, atol=0.0)
    ratio = -float(t.thrust(1100)) / float(t.thrust(1900))
    assert 0.74 < ratio < 0.80


def test_set_pwm_clamps():
    bank = ThrusterBank()
    bank.set_pwm([1000, 2000, 1500, 1100, 1900, 1234])
    assert_allclose(bank.pwm_us, [1100, 1900, 1500, 1100, 1900, 1234])


def test_voltage_outside_tables_rejected():
    with pytest.raises(ValueError, match=r"voltage"):
        load_t200_table(18.0)
    with pytest.raises(ValueError, match=r"sim\.thrusters\.battery_voltage_v: expected a voltage"):
        ThrusterParams.from_dict({"battery_voltage_v": 11.0}, path="sim.thrusters")
