"""The simulated battery: a Blue Robotics 4S Li-ion pack (18 Ah, 14.8 V nominal).

Open-circuit voltage falling linearly with the energy drawn, a small sag under load
(internal resistance) and a small hotel load besides the thrusters.
"""

from __future__ import annotations

__all__ = ["Battery", "CAPACITY_J"]

CAPACITY_J = 18.0 * 14.8 * 3600.0  #: energy of a full pack (J)
_V_FULL = 14.8  # V, open circuit when full
_V_EMPTY = 12.8  # V, open circuit when empty
_R_OHM = 0.02  # internal resistance
_HOTEL_LOAD_W = 10.0  # electronics, lights off


class Battery:
    """Energy drawn, terminal voltage and current.

    Attributes
    ----------
    energy_j : float
        Energy drawn since boot (J).
    voltage_v : float
        Terminal voltage (V).
    current_a : float
        Current drawn (A).
    """

    def __init__(self, full_v: float = _V_FULL) -> None:
        """``full_v``: open-circuit voltage (V) of the full pack; the curve scales with it (the
        same per-cell discharge; a 12 V pack is what a profile's ``sim.battery_v`` 12 gives
        the thrusters, and SYS_STATUS must report the same pack)."""
        self.energy_j = 0.0
        self._v_full = float(full_v)
        self._v_empty = _V_EMPTY * self._v_full / _V_FULL
        self.voltage_v = self._v_full
        self.current_a = 0.0

    def update(self, thruster_power_w: float, dt_s: float) -> None:
        """Draw ``thruster_power_w`` (W) plus the hotel load for ``dt_s`` seconds."""
        power = thruster_power_w + _HOTEL_LOAD_W
        self.energy_j += power * dt_s
        frac = min(1.0, self.energy_j / CAPACITY_J)
        v_oc = self._v_full - (self._v_full - self._v_empty) * frac
        self.current_a = power / v_oc
        self.voltage_v = v_oc - _R_OHM * self.current_a

    @property
    def remaining_pct(self) -> int:
        """Charge left (%), as SYS_STATUS.battery_remaining."""
        return int(round(100.0 * max(0.0, 1.0 - self.energy_j / CAPACITY_J)))
