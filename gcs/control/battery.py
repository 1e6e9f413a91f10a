"""The battery voltage the thrust model uses: SYS_STATUS reports, filtered, floored, with a fallback.

A T200's thrust at a given command grows with its supply voltage (the 12 V and 16 V tables:
1.28 and 1.82 kgf at 1700 us, :mod:`gcs.control.t200`), so the allocator's curve should be
the one at the pack's voltage, which the vehicle reports in SYS_STATUS.voltage_battery
(uint16, mV; UINT16_MAX = "not sent by the autopilot", MAVLink common.xml, SYS_STATUS).

:class:`VoltageEstimator` is pure: every report and every read carries its time (s, one
time base; the runtime passes the clock's receive time, since SYS_STATUS has no timestamp
of its own). Its rules:

* **garbage is ignored**: a report that is not finite, <= 0 V (no battery monitor), the
  65.535 V "unknown" marker, or outside :data:`PLAUSIBLE_V` (no 4S pack reads that: a
  miscalibrated monitor) neither feeds the filter nor counts as a report;
* **low-pass**: a first-order filter with time constant :attr:`tau_s`, discretised exactly
  for irregular samples, ``v += (1 - exp(-dt / tau)) (x - v)``; the first report after
  none (or after a stale spell) initialises it (no ramp from the fallback);
* **floor**: the model voltage is clamped to [:data:`FLOOR_V`, :data:`CEILING_V`], the range
  of the T200 tables: below 12 V a measured curve would have to be extrapolated, which is
  not trustworthy (:meth:`T200Curve.at_voltage` clamps the same way);
  :attr:`VoltageReading.clamped` says when it happened;
* **stale**: no usable report for :attr:`stale_s` s -> the fallback voltage (the profile's
  ``output.battery_v``), source ``"fallback"``.

Why tau = 5 s (:data:`DEFAULT_TAU_S`): the voltage under load sags at once with the current
(internal resistance; ArduSub's own SITL model takes 0.5 V per thruster at full command,
libraries/AP_HAL_SITL/SITL_State_common.cpp, update_voltage_current), so a reported voltage
moves with every thrust step of the controller, on its time scale (0.1-1 s). Following that
would make the allocation gain move with the demand (more demand -> less voltage -> more
command), a feedback the controller does not model. The pack's open-circuit voltage falls
over minutes to hours. 5 s passes the discharge and attenuates a 1 Hz load ripple about
30 times (|H| = 1 / sqrt(1 + (2 pi f tau)^2)); at the 2 Hz SYS_STATUS rate the app asks for
it averages about 10 reports. The load sag that remains in the filtered value is the mean
sag, which the thrusters do see.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from .t200 import V_MAX, V_MIN

__all__ = ["VoltageEstimator", "VoltageReading", "FLOOR_V", "CEILING_V", "PLAUSIBLE_V", "UNKNOWN_V",
           "DEFAULT_TAU_S", "DEFAULT_STALE_S", "usable_report"]

FLOOR_V = V_MIN  #: V, the lowest T200 table (gcs/data/t200-12v.csv)
CEILING_V = V_MAX  #: V, the highest T200 table (gcs/data/t200-16v.csv)
#: V, reports outside this are garbage (a 4S pack is 12-16.8 V; a 3S or 6S pack would still pass)
PLAUSIBLE_V = (6.0, 30.0)
UNKNOWN_V = 65.535  #: SYS_STATUS.voltage_battery = UINT16_MAX mV: "not sent by the autopilot"
DEFAULT_TAU_S = 5.0  #: s, the filter's time constant (see the module docstring)
#: s without a usable report before the fallback: 10 missed reports at the 2 Hz the app asks for
DEFAULT_STALE_S = 5.0


def usable_report(voltage_v: float) -> bool:
    """Whether a SYS_STATUS voltage (V) is a measurement (not 0, the unknown marker, NaN or absurd)."""
    lo, hi = PLAUSIBLE_V
    return math.isfinite(voltage_v) and lo <= voltage_v <= hi and voltage_v < UNKNOWN_V - 1e-6


@dataclass(frozen=True, slots=True)
class VoltageReading:
    """The voltage the thrust model uses now."""

    voltage_v: float  #: V, in [FLOOR_V, CEILING_V]
    source: str  #: "reported" (the filtered reports) or "fallback" (the profile's value)
    filtered_v: float  #: V, the filtered report before the clamp (NaN on the fallback)
    clamped: bool  #: the filtered report was outside [FLOOR_V, CEILING_V] and was clamped


class VoltageEstimator:
    """Filtered battery voltage from SYS_STATUS reports (pure: times are arguments, s).

    Parameters
    ----------
    fallback_v : float
        V used before the first usable report and when the reports are stale.
    tau_s : float
        Time constant of the first-order low-pass (s, > 0).
    stale_s : float
        A report older than this (s, > 0) no longer counts.
    """

    def __init__(self, fallback_v: float, tau_s: float = DEFAULT_TAU_S, stale_s: float = DEFAULT_STALE_S) -> None:
        if not (tau_s > 0.0 and stale_s > 0.0):
            raise ValueError(f"tau_s and stale_s must be > 0, got {tau_s!r}, {stale_s!r}")
        if not math.isfinite(fallback_v):
            raise ValueError(f"fallback_v must be finite, got {fallback_v!r}")
        self.fallback_v = float(fallback_v)
        self.tau_s = float(tau_s)
        self.stale_s = float(stale_s)
        self._v = math.nan  # filter state (V); NaN: no report in the current run of reports
        self._t_last = -math.inf  # time of the last usable report (s)
        self.ignored = 0  #: reports ignored as garbage

    def update(self, t_s: float, voltage_v: float) -> bool:
        """Take in one report ``voltage_v`` (V) made at ``t_s`` (s). Returns whether it was used.

        A report not newer than the last one is ignored (the same message read twice)."""
        if not usable_report(voltage_v):
            self.ignored += 1
            return False
        if t_s <= self._t_last:
            return False
        dt = t_s - self._t_last
        if not math.isfinite(self._v) or dt > self.stale_s:
            self._v = float(voltage_v)  # the first report of a run: start there
        else:
            self._v += -math.expm1(-dt / self.tau_s) * (voltage_v - self._v)
        self._t_last = t_s
        return True

    def fresh(self, now_s: float) -> bool:
        """Whether a usable report came within :attr:`stale_s` before ``now_s`` (s)."""
        return math.isfinite(self._v) and now_s - self._t_last <= self.stale_s

    def reading(self, now_s: float) -> VoltageReading:
        """The voltage the model uses at ``now_s`` (s): the clamped filter, or the fallback."""
        if not self.fresh(now_s):
            fb = min(max(self.fallback_v, FLOOR_V), CEILING_V)
            return VoltageReading(fb, "fallback", math.nan, fb != self.fallback_v)
        v = self._v
        used = min(max(v, FLOOR_V), CEILING_V)
        return VoltageReading(used, "reported", v, used != v)
