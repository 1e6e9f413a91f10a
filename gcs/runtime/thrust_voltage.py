"""The battery voltage the allocator's T200 curve is taken at, step by step.

``output.thrust_voltage: reported`` (the default): the vehicle's SYS_STATUS voltage through
:class:`gcs.control.battery.VoltageEstimator` (filtered, clamped to the tables' 12-16 V,
``output.battery_v`` while the reports are missing or stale); the allocator swaps its curve
when that voltage moves by more than :data:`gcs.control.t200.VOLTAGE_STEP_V`
(:meth:`gcs.control.Allocator.follow_voltage`). ``fixed``: ``output.battery_v`` always.

:meth:`ThrustVoltage.follow` runs once per control step AFTER the command is out (the
estimator and a curve swap stay off the command's path): it counts the voltage the step
used, then takes in the newest report for the next step. Times are clock s (the report's
receive time: SYS_STATUS carries no timestamp of its own).
"""

from __future__ import annotations

import math
from collections.abc import Sequence

from gcs.control import Allocator, T200Curve
from gcs.control.battery import CEILING_V, FLOOR_V, VoltageEstimator, VoltageReading
from gcs.control.t200 import VOLTAGE_STEP_V
from gcs.samples import Battery, Sample

__all__ = ["ThrustVoltage", "replay_model_v"]


class ThrustVoltage:
    """Keeps ``allocator``'s curve at the voltage the thrusters see (or at ``fallback_v``).

    Parameters
    ----------
    allocator : Allocator
        Its curve is swapped (:meth:`Allocator.follow_voltage`).
    fallback_v : float
        ``output.battery_v`` (V): the voltage when nothing usable is reported.
    follow : bool
        False (``thrust_voltage: fixed``): the curve stays at ``fallback_v``.
    """

    def __init__(self, allocator: Allocator, fallback_v: float, follow: bool = True,
                 estimator: VoltageEstimator | None = None) -> None:
        self.allocator = allocator
        self.fallback_v = float(fallback_v)
        self.following = bool(follow)
        self.estimator = estimator or VoltageEstimator(fallback_v)
        #: "reported", "fallback" (following, nothing usable reported) or "fixed"
        self.source = "fallback" if follow else "fixed"
        self.clamped = False  #: the reported voltage is outside the tables and was clamped
        self.reading: VoltageReading | None = None  #: the estimator's last reading (None: fixed, or before any)
        self._seen_rx: float | None = None
        self._announced = False  # the first follow() says where the voltage comes from
        # per step: the voltage used (V): count, sum, min, max; steps per source
        self._n = 0
        self._sum = 0.0
        self._min = math.inf
        self._max = -math.inf
        self._steps: dict[str, int] = {}

    @property
    def model_v(self) -> float:
        """The voltage (V) of the curve the allocator uses now."""
        v = self.allocator.curve.volts
        return self.fallback_v if v is None else v

    def follow(self, now_s: float, battery: Sample[Battery] | None, count: bool = True) -> str | None:
        """One step's bookkeeping at ``now_s`` (clock s), after its command: count the voltage
        the step used (``count``), take in ``battery`` (the newest SYS_STATUS, read once per
        receive time) and move the curve. Returns a note when the source (or the clamp)
        changes, else None."""
        if count:
            v = self.model_v
            self._n += 1
            self._sum += v
            self._min = min(self._min, v)
            self._max = max(self._max, v)
            self._steps[self.source] = self._steps.get(self.source, 0) + 1
        if not self.following:
            if self._announced:
                return None
            self._announced = True
            return f"thrust model: the T200 curve at output.battery_v {self.fallback_v:g} V (thrust_voltage: fixed)"
        est = self.estimator
        if battery is not None and battery.t_rx != self._seen_rx:
            self._seen_rx = battery.t_rx
            est.update(battery.t_rx, battery.value.voltage_v)
        r = self.reading = est.reading(now_s)
        self.allocator.follow_voltage(r.voltage_v)
        clamped = r.clamped
        if self.clamped and r.source == "reported" and not clamped:
            # a voltage hovering at a table's end: out of the clamp only a grid step inside (one note, not many)
            clamped = not (FLOOR_V + VOLTAGE_STEP_V <= r.filtered_v <= CEILING_V - VOLTAGE_STEP_V)
        if self._announced and r.source == self.source and clamped == self.clamped:
            return None
        first, self._announced = not self._announced, True
        self.source, self.clamped = r.source, clamped
        if r.source == "fallback":
            why = ("no usable battery voltage from the vehicle yet" if first else
                   f"no usable battery voltage from the vehicle for {est.stale_s:g} s")
            return f"thrust model: {why}: the T200 curve at output.battery_v {self.model_v:g} V"
        if r.clamped:
            edge = "below" if r.filtered_v < FLOOR_V else "above"
            return (f"thrust model: the vehicle reports {r.filtered_v:.2f} V, {edge} the T200 tables (12-16 V): "
                    f"the curve at {self.model_v:g} V")
        return f"thrust model: follows the vehicle's battery voltage ({r.voltage_v:.2f} V reported, filtered)"

    def summary(self) -> dict[str, object]:
        """metrics.json's ``battery_model_v``: the voltage the model used (V) over the steps
        (min, mean, max), the source of most steps and the steps per source."""
        n = self._n
        source = max(self._steps, key=lambda k: self._steps[k]) if self._steps else self.source
        return {  # V to 0.1 mV (the reports are in mV)
            "min": round(self._min, 4) if n else None,
            "mean": round(self._sum / n, 4) if n else None,
            "max": round(self._max, 4) if n else None,
            "source": source,
            "steps": dict(sorted(self._steps.items())),
            "mode": "reported" if self.following else "fixed",
            "fallback_v": self.fallback_v,
            "ignored_reports": self.estimator.ignored,
        }


def replay_model_v(fallback_v: float, follow: bool, reports: Sequence[tuple[float, float]],
                   steps_t: Sequence[float]) -> list[float]:
    """The voltage (V) the thrust model used at each step, replayed as the mission ran it:
    ``reports`` the SYS_STATUS (receive time s, voltage V) in time order, ``steps_t`` the
    steps' times (s, the same clock). For a run rebuilt from its tlog (gcs.report)."""
    tv = ThrustVoltage(Allocator(curve=T200Curve.at_voltage(fallback_v)), fallback_v, follow)
    out: list[float] = []
    latest: Sample[Battery] | None = None
    j = 0
    for k, t in enumerate(steps_t):
        while j < len(reports) and reports[j][0] <= t:
            latest = Sample(Battery(reports[j][1], -0.01, -1), 0.0, reports[j][0])
            j += 1
        if k == 0:
            tv.follow(t, latest, count=False)
        out.append(tv.model_v)
        tv.follow(t, latest)
    return out
