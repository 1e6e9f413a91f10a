"""The simulated ArduSub's parts on their own, without a vehicle around them."""

from __future__ import annotations

import pytest

from sitl.ardusub.battery import CAPACITY_AH, HOTEL_LOAD_W, R_INTERNAL_OHM, Battery
from sitl.ardusub.failsafes import Failsafes
from sitl.ardusub.modes import Mode
from sitl.ardusub.rc_input import Buttons, PilotGain, RcInput
from sitl.vehicle_params import ParamStore


def test_buttons_act_on_press_not_while_held_and_not_with_shift():
    b = Buttons()
    assert b.pressed(1 << 11) == [11]
    assert b.pressed(1 << 11) == []  # held
    assert b.pressed((1 << 11) | (1 << 2) | (1 << 1)) == [1, 2]
    assert b.pressed(0) == []
    assert b.pressed((1 << 5) | (1 << 4)) == []  # shift held: nothing


def test_gcs_failsafe_fires_once_after_the_timeout_and_asks_for_its_mode():
    fs = Failsafes(ParamStore({"FS_GCS_ENABLE": 3, "FS_GCS_TIMEOUT": 5.0}))
    assert fs.check_gcs(100.0, armed=True, gcs_sysid=255) is None  # no GCS seen yet: nothing to lose
    fs.gcs_seen(10.0)
    assert fs.check_gcs(14.99, armed=True, gcs_sysid=255) is None
    trig = fs.check_gcs(15.0, armed=True, gcs_sysid=255)
    assert trig is not None and trig.mode == Mode.ALT_HOLD and not trig.disarm
    assert trig.text == "MYGCS: 255, heartbeat lost" and fs.active
    assert fs.check_gcs(16.0, armed=True, gcs_sysid=255) is None  # fired once
    fs.gcs_seen(16.5)
    assert not fs.active


def test_pilot_failsafe_counts_from_arming_and_disarms_with_action_2():
    fs = Failsafes(ParamStore({"FS_PILOT_INPUT": 2, "FS_PILOT_TIMEOUT": 1.0}))
    fs.armed(50.0)
    assert fs.check_pilot(50.9, armed=True) is None
    trig = fs.check_pilot(51.0, armed=True)
    assert trig is not None and trig.neutral_sticks and trig.disarm and trig.mode is None


def test_rc_override_expires_and_manual_mode_sticks_are_normalised():
    rc = RcInput(ParamStore({"RC_OVERRIDE_TIME": 3.0}))
    rc.set(3, 1900, 0.0)
    assert rc.norm(3) == 1.0 and rc.channel(4) == 1500
    rc.expire(2.9)
    assert rc.channel(3) == 1900
    rc.expire(3.0)
    assert rc.channel(3) == 1500


def test_pilot_gain_steps_and_announces():
    gain = PilotGain(ParamStore())
    start = gain.value
    text = gain.step(+1)
    assert gain.value > start and text == f"#Gain: {gain.value * 100:2.0f}%"


def test_battery_drains_with_power():
    bat = Battery(16.8)  # full
    amps = 0.5 * CAPACITY_AH / 0.5  # A: half the pack (Ah) in 0.5 h
    bat.update(thruster_power_w=amps * 16.8 - HOTEL_LOAD_W, dt_s=1800.0)
    assert bat.remaining_pct == 50  # the charge drawn at the start's voltage, as the firmware counts it
    # open circuit at 50 %: 4 x 3.74 V, less R I at the current the load draws at the terminal voltage
    v = bat.voltage_v
    assert v == pytest.approx(4 * 3.74 - R_INTERNAL_OHM * amps * 16.8 / v, abs=1e-9)
    assert bat.current_a == pytest.approx(amps * 16.8 / v)
