"""The battery voltage ArduSub's SITL reports, which the JSON physics' thrusters must see.

With ``--model JSON`` the firmware does not take the battery from the physics: SIM_JSON's
keytable has no battery key (libraries/SITL/SIM_JSON.h, ``keytable[17]``), so the FDM's
``battery_voltage`` stays 0 (the Aircraft object is zero-filled: ArduPilot's ``operator new``
is ``calloc``, libraries/AP_Common/c++.cpp) and ``SITL_State_Common::update_voltage_current``
(libraries/AP_HAL_SITL/SITL_State_common.cpp) takes its ArduSub branch::

    voltage = SIM_BATT_VOLTAGE - sum over SERVO1..6 of 0.5 V * |pwm - 1500| / 500

from the same servo outputs it sends the physics (SITL_State.cpp ``_simulator_servos``,
SIM_JSON.cpp ``output_servos``). SIM_BATT_VOLTAGE defaults to 12.6 V (libraries/SITL/SITL.cpp).
The analog battery monitor (BATT_MONITOR 4, Tools/autotest/default_params/sub.parm) reads that
back and SYS_STATUS reports it: 12.6 V at rest, ~12.35 V with the thrusters working, as the
firmware's tlogs showed. A physics that drove its T200s at another voltage (this project's
sent 14.8 V) would give ~25 % more thrust per command than the voltage the app is told.
"""

from __future__ import annotations

from collections.abc import Sequence

__all__ = ["SIM_BATT_VOLTAGE_DEFAULT", "FIRMWARE_SAG_V", "firmware_battery_v"]

#: V, ArduPilot's default SIM_BATT_VOLTAGE (libraries/SITL/SITL.cpp, AP_GROUPINFO "BATT_VOLTAGE")
SIM_BATT_VOLTAGE_DEFAULT = 12.6
#: V per motor at |pwm - 1500| = 500 us, ArduSub's SITL battery sag (SITL_State_common.cpp)
FIRMWARE_SAG_V = 0.5


def firmware_battery_v(sim_batt_v: float, pwm_us: Sequence[float]) -> float:
    """The battery voltage (V) ArduSub's SITL reports for servo outputs ``pwm_us`` (SERVO1..6,
    us): ``sim_batt_v - 0.5 sum |pwm - 1500| / 500``. A 0 us "no pulse" counts as the firmware
    counts it (|0 - 1500| / 500 = 3); the thrusters then hold still anyway."""
    return sim_batt_v - FIRMWARE_SAG_V * sum(abs(float(p) - 1500.0) / 500.0 for p in pwm_us[:6])
