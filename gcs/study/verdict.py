"""How a flown run measures up: one verdict per axis from its samples (pure: arrays in).

The figures the firmware-gap benchmark and the firmware tests judge a run by, the same for
the embedded simulator and the real firmware (both write ``telemetry.csv``):

* ``rmse`` — RMSE of the app's tracking error from ``t0 + t_b`` on (m / rad), the paper's
  window (NOTES 7), as ``metrics.json`` gives it;
* ``max_after`` — the largest |error| from ``t0 + band_from * t_b`` on (default 1.1 t_b:
  "in its band from 1.1 t_b on", issue 21);
* ``in_band_from_s`` — the mission time from which |error| stays inside the band (2 cm,
  2 deg) to the end of the run; ``None`` if it never settles;
* ``half_ratio`` — |e(t0 + t_b/2)| / |e(t0)|, the predefined-time property's mid-point
  (a time-base generator of exponent ~1 gives ~0.5);
* ``osc`` / ``cycle`` — :func:`gcs.study.limitcycle.oscillation` of the error after t_b,
  and whether it is a limit cycle (:func:`~gcs.study.limitcycle.is_limit_cycle`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from numpy.typing import ArrayLike

from gcs.study.limitcycle import OSC_RMS, Oscillation, is_limit_cycle, oscillation

__all__ = ["BAND", "AxisVerdict", "RunVerdict", "judge_axis", "judge_run"]

#: The "on the trajectory" bands: m (depth), rad (heading).
BAND = {"depth": 0.02, "yaw": math.radians(2.0)}


@dataclass(frozen=True)
class AxisVerdict:
    """One axis of one run; errors in m (depth) or rad (heading), times in s (mission time)."""

    rmse: float
    max_after: float
    in_band_from_s: float | None
    half_ratio: float
    osc: Oscillation
    cycle: bool

    def in_band_by(self, t_s: float) -> bool:
        """Inside the band from ``t_s`` on (and to the end)."""
        return self.in_band_from_s is not None and self.in_band_from_s <= t_s + 1e-9


@dataclass(frozen=True)
class RunVerdict:
    """Both axes of one run, with the window it was judged on (s)."""

    depth: AxisVerdict
    yaw: AxisVerdict
    t0_s: float
    t_b_s: float


def judge_axis(t_s: ArrayLike, err: ArrayLike, t0_s: float, t_b_s: float, band: float,
               osc_rms: float, band_from: float = 1.1) -> AxisVerdict:
    """The verdict on one error series ``err`` (m or rad, already wrapped for angles) sampled
    at ``t_s`` (s, increasing); the controller started at ``t0_s`` with convergence time
    ``t_b_s`` (s)."""
    t = np.asarray(t_s, dtype=float)
    e = np.asarray(err, dtype=float)
    ok = np.isfinite(e)
    t, e = t[ok], e[ok]
    if t.size < 2:
        nan = float("nan")
        return AxisVerdict(nan, nan, None, nan, Oscillation(0.0, 0.0, 0.0), False)
    after = t >= t0_s + t_b_s - 1e-9
    rmse = float(np.sqrt(np.mean(e[after] ** 2))) if after.any() else float("nan")
    late = t >= t0_s + band_from * t_b_s - 1e-9
    max_after = float(np.max(np.abs(e[late]))) if late.any() else float("nan")
    outside = np.flatnonzero(np.abs(e) > band)
    if outside.size == 0:
        in_band: float | None = float(t[0])
    elif outside[-1] + 1 < t.size:
        in_band = float(t[outside[-1] + 1])
    else:
        in_band = None
    e0 = abs(float(np.interp(t0_s, t, e)))
    half = abs(float(np.interp(t0_s + t_b_s / 2, t, e)))
    dt = float(np.median(np.diff(t)))
    osc = oscillation(e[after], dt)
    return AxisVerdict(rmse, max_after, in_band, half / e0 if e0 > 0 else float("nan"), osc,
                       is_limit_cycle(osc, osc_rms))


def judge_run(run_dir: str | Path, band_from: float = 1.1) -> RunVerdict:
    """The verdict on a run directory's ``telemetry.csv`` (or tlog), as
    :func:`gcs.report.runs.load_run` reads it, on the depth estimate the app flew on;
    ``t_b`` is the profile's (SMC-FT) or, for
    other controllers, the RMSE window's start (``metrics.rmse_window_start``'s 5 s)."""
    from gcs.report.runs import load_run

    run = load_run(run_dir)
    s = run.series
    t = s["t_s"]
    tb = run.t_b_s if run.t_b_s is not None else 5.0
    # the depth the app flew on (its estimate, as metrics.json judges it); the reading when
    # the run has no estimate column (a tlog)
    z = s.get("depth_est_m")
    z = s["depth_m"] if z is None or not np.isfinite(z).any() else z
    e_z = z - s["depth_d_m"]
    e_y = np.radians((s["yaw_deg"] - s["yaw_d_deg"] + 180.0) % 360.0 - 180.0)
    t0 = run.t0_controller_s
    return RunVerdict(judge_axis(t, e_z, t0, tb, BAND["depth"], OSC_RMS["depth"], band_from),
                      judge_axis(t, e_y, t0, tb, BAND["yaw"], OSC_RMS["yaw"], band_from), t0, tb)
