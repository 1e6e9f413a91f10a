"""The simulated battery: a Blue Robotics 4S Li-ion pack (18 Ah, 14.8 V nominal, 16.8 V full).

The pack's state is the charge drawn (C). Its open-circuit voltage follows the state of
charge along a 4S Li-ion curve (:data:`OCV_PER_CELL`, x 4), and its terminal voltage is
the open-circuit voltage less the internal resistance times the current. The current is
that of the load (thrusters + hotel, W) at the terminal voltage, ``V = OCV - R P / V``:
solved exactly, ``V = (OCV + sqrt(OCV^2 - 4 R P)) / 2``.

Where a profile's ``sim.battery_v`` enters: it is the pack's open-circuit voltage at the
start (the state of charge is read off the curve: 14.8 V is ~45 %, 16 V ~82 %, 12 V
empty), so a profile's voltage keeps its meaning; the pack then sags with the charge
drawn and the load. A 60 s dive at ~100 W draws 100 W x 60 s / 14.8 V = 0.11 Ah, 0.6 %
of 18 Ah: the open-circuit voltage moves by a few mV (mid-curve), and the load sag
(R I, ~0.15 V at 100 W) is most of what a mission sees. That is the physics, not
exaggerated. Sources and assumptions: docs/sensor-models.md, "Battery".

SYS_STATUS.battery_remaining is the firmware's own estimate, not the chemistry: ArduPilot
counts the charge drawn against BATT_CAPACITY from 100 % at boot
(AP_BattMonitor_Backend::capacity_remaining_pct), so it starts at 100 % whatever the
voltage.
"""

from __future__ import annotations

import bisect
import math

__all__ = ["Battery", "CAPACITY_AH", "CAPACITY_C", "OCV_PER_CELL", "CELLS", "R_INTERNAL_OHM", "HOTEL_LOAD_W",
           "open_circuit_v", "state_of_charge"]

CAPACITY_AH = 18.0  #: Blue Robotics Lithium-ion Battery (14.8 V, 18 Ah)
CAPACITY_C = CAPACITY_AH * 3600.0  #: the same in coulombs
CELLS = 4  #: in series (4S: 14.8 V nominal, 16.8 V full)
#: (state of charge, open-circuit V per cell) of a Li-ion NMC cell at rest: 4.20 V full,
#: 3.7 V nominal near mid-charge, ~3.4 V (13.5 V a pack) near empty, 3.0 V (12 V) at the
#: cut-off. A representative curve (rounded), not a measurement of this pack.
OCV_PER_CELL = ((0.00, 3.00), (0.05, 3.30), (0.10, 3.45), (0.20, 3.55), (0.30, 3.62), (0.40, 3.68),
                (0.50, 3.74), (0.60, 3.81), (0.70, 3.90), (0.80, 3.98), (0.90, 4.07), (1.00, 4.20))
#: ohm, the pack's internal resistance (cells + wiring), assumed: 4 cells in series of
#: ~30 mOhm each, several in parallel, plus the connectors
R_INTERNAL_OHM = 0.02
HOTEL_LOAD_W = 10.0  #: electronics, lights off

_SOC = [s for s, _ in OCV_PER_CELL]
_OCV = [v * CELLS for _, v in OCV_PER_CELL]


def open_circuit_v(soc: float) -> float:
    """Open-circuit voltage (V) of the pack at state of charge ``soc`` (clamped to [0, 1])."""
    s = min(max(soc, 0.0), 1.0)
    j = min(bisect.bisect_right(_SOC, s) - 1, len(_SOC) - 2)
    return _OCV[j] + (_OCV[j + 1] - _OCV[j]) * (s - _SOC[j]) / (_SOC[j + 1] - _SOC[j])


def state_of_charge(ocv_v: float) -> float:
    """The state of charge whose open-circuit voltage is ``ocv_v`` (V; clamped to the curve)."""
    v = min(max(ocv_v, _OCV[0]), _OCV[-1])
    j = min(bisect.bisect_right(_OCV, v) - 1, len(_OCV) - 2)
    return _SOC[j] + (_SOC[j + 1] - _SOC[j]) * (v - _OCV[j]) / (_OCV[j + 1] - _OCV[j])


class Battery:
    """Charge drawn, terminal voltage and current of the pack.

    Parameters
    ----------
    start_v : float
        Open-circuit voltage (V) at the start (``sim.battery_v``): sets the state of charge.

    Attributes
    ----------
    drawn_c : float
        Charge drawn since boot (C).
    voltage_v : float
        Terminal voltage (V): what the thrusters see and SYS_STATUS reports.
    current_a : float
        Current drawn (A).
    """

    def __init__(self, start_v: float = 14.8) -> None:
        self.start_soc = state_of_charge(float(start_v))
        self.drawn_c = 0.0
        self.current_a = 0.0
        self.voltage_v = open_circuit_v(self.start_soc)

    @property
    def soc(self) -> float:
        """State of charge now (0..1; below 0 the pack is past its cut-off)."""
        return self.start_soc - self.drawn_c / CAPACITY_C

    def update(self, thruster_power_w: float, dt_s: float) -> None:
        """Draw ``thruster_power_w`` (W) plus the hotel load for ``dt_s`` seconds."""
        power = thruster_power_w + HOTEL_LOAD_W
        self.drawn_c += power / self.voltage_v * dt_s  # at the voltage the step starts at (explicit)
        v_oc = open_circuit_v(self.soc)
        disc = v_oc * v_oc - 4.0 * R_INTERNAL_OHM * power
        # beyond the pack's largest power (OCV^2 / 4R, ~2.7 kW at 14.8 V) the voltage is OCV / 2
        v = 0.5 * (v_oc + math.sqrt(disc)) if disc > 0.0 else 0.5 * v_oc
        self.voltage_v = v
        self.current_a = power / v

    @property
    def remaining_pct(self) -> int:
        """SYS_STATUS.battery_remaining (%): the charge drawn against the capacity, from 100 %
        at boot, as ArduPilot counts it."""
        return int(round(100.0 * max(0.0, 1.0 - self.drawn_c / CAPACITY_C)))
