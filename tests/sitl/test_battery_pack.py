"""The simulated 4S pack: open-circuit curve, load sag, charge drawn, and the thrusters on its voltage."""

from __future__ import annotations

import math

import numpy as np
import pytest

from sitl.ardusub import ArduSubVehicle
from sitl.ardusub.battery import (
    CAPACITY_C,
    HOTEL_LOAD_W,
    R_INTERNAL_OHM,
    Battery,
    open_circuit_v,
    state_of_charge,
)
from sitl.ardusub.boot import BOOTED_S
from sitl.model import BlueROV2Sim
from sitl.params import ThrusterParams
from sitl.thrusters import load_t200_table


def test_the_open_circuit_curve_of_a_4s_pack():
    assert open_circuit_v(1.0) == pytest.approx(16.8) and open_circuit_v(0.0) == pytest.approx(12.0)
    assert 13.2 < open_circuit_v(0.07) < 13.8  # ~13.5 V near empty
    for v in (12.0, 13.5, 14.8, 16.0, 16.8):
        assert open_circuit_v(state_of_charge(v)) == pytest.approx(v)
    assert 0.35 < state_of_charge(14.8) < 0.5  # 3.7 V a cell: near mid-charge
    socs = np.linspace(0, 1, 101)
    assert np.all(np.diff([open_circuit_v(s) for s in socs]) > 0)


def test_the_terminal_voltage_is_the_open_circuit_one_less_r_i_at_the_load():
    bat = Battery(14.8)
    assert bat.voltage_v == pytest.approx(14.8) and bat.remaining_pct == 100  # at rest, as the profile says
    bat.update(500.0, 1e-3)
    v, p = bat.voltage_v, 500.0 + HOTEL_LOAD_W
    ocv = open_circuit_v(bat.soc)
    assert v == pytest.approx(ocv - R_INTERNAL_OHM * p / v, abs=1e-12)  # V = OCV - R P / V
    assert bat.current_a == pytest.approx(p / v)
    assert 0.65 < 14.8 - v < 0.8  # ~0.7 V at 510 W (34 A through 20 mOhm)


def test_a_60_s_dive_at_100_w_draws_little_of_the_pack():
    """100 W for 60 s is 0.6 % of 18 Ah: the open-circuit voltage moves by millivolts, not volts."""
    bat = Battery(14.8)
    for _ in range(600):
        bat.update(100.0, 0.1)
    drawn_ah = bat.drawn_c / 3600.0
    assert drawn_ah == pytest.approx(110.0 * 60.0 / 14.7 / 3600.0, rel=0.02)
    assert bat.drawn_c / CAPACITY_C < 0.007
    drop = 14.8 - open_circuit_v(bat.soc)
    assert 0.0 < drop < 0.02
    assert bat.remaining_pct == 99


def _armed(start_v):
    sim = BlueROV2Sim(thrusters=ThrusterParams(battery_voltage_v=start_v), initial_depth_m=3.0)
    return ArduSubVehicle(sim, boot_elapsed_s=BOOTED_S, params={"FS_PILOT_INPUT": 0})


def test_the_thrusters_run_at_the_pack_voltage_sys_status_reports(make_vehicle, new_gcs):
    v = make_vehicle(initial_depth_m=3.0, params={"FS_PILOT_INPUT": 0})
    g = new_gcs(v)
    g.run(2.0)
    g.manual()
    g.set_mode(19)
    g.arm()
    msgs = g.run(5.0, each=lambda: (g.manual(z=0, x=1000), g.heartbeat()))
    s = g.of_type(msgs, "SYS_STATUS")[-1]
    bank = v.sim.thruster_bank
    assert 14.0 < bank.supply_v < 14.7  # sagging under the load (tens of A)
    assert abs(s.voltage_battery - bank.supply_v * 1000) < 5  # mV, the same pack (a few ticks earlier)
    want = load_t200_table(bank.supply_v).thrust(bank.pwm_us)
    assert np.allclose(bank.commanded_thrust_n, want, rtol=1e-9, atol=1e-9)
    rest = load_t200_table(14.8).thrust(bank.pwm_us)
    assert np.max(np.abs(bank.commanded_thrust_n)) < np.max(np.abs(rest))  # less thrust than at 14.8 V


def test_a_12_v_pack_reports_12_v_and_drives_the_thrusters_on_the_12_v_table(new_gcs):
    v = _armed(12.0)
    g = new_gcs(v)
    s = g.of_type(g.run(1.0), "SYS_STATUS")[-1]
    assert 11.9 < s.voltage_battery / 1000.0 <= 12.0
    assert v.sim.thruster_bank.supply_v < 12.0  # below the tables: their 12 V end is used
    bank = v.sim.thruster_bank
    bank.set_pwm(np.full(6, 1700.0))
    assert np.allclose(bank.commanded_thrust_n, load_t200_table(12.0).thrust(np.full(6, 1700.0)), rtol=1e-12)


def test_the_pack_is_deterministic():
    a, b = _armed(14.8), _armed(14.8)
    for veh in (a, b):
        veh.sim.thruster_bank.set_pwm(np.full(6, 1650.0))
        veh.advance(3.0)
    assert a.sim.thruster_bank.supply_v == b.sim.thruster_bank.supply_v
    assert not math.isclose(a.sim.thruster_bank.supply_v, 14.8, abs_tol=1e-3)
