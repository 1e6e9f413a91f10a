"""The depth sensor check: can the profile's depth band be held on the selected depth source?

Pure: a function of the :class:`~gcs.preflight.checks.Observation` (each depth source's
messages over the watch window, :class:`~gcs.preflight.checks.DepthSeries`, converted by the
vehicle facade as the mission converts them) and the profile. For each depth source present
(SCALED_PRESSURE2 the Bar30, SCALED_PRESSURE baro 1, GLOBAL_POSITION_INT.relative_alt the
EKF's depth, LOCAL_POSITION_NED.z with a DVL) it measures (:func:`measure`):

- the message rate and the **new values** per second: a message that repeats the last value
  is not a new value (ArduSub publishes its barometers at 10 Hz whatever the stream rate:
  ``docs/sensor-models.md``);
- the **noise** (m), with the vehicle's own motion during the window taken out. A raw
  sensor's (the pressures: white noise) from the second differences of its new values
  (:func:`_difference_std`): a line over the window left 6.7 mm of "noise" for 0.35 mm on
  the simulator's accelerating, rising vehicle, and a parabola 4 mm where it reached the
  surface mid-window (the booting vehicle of ``tests/preflight``). An estimator's
  output (:data:`FILTERED`, the EKF's depth) about its least-squares parabola over the whole
  window (:data:`TREND_DEGREE`): its error wanders slowly, which differences would not see,
  and the trend leaves that in (a vehicle's motion only makes it look noisier: never
  recommended for a wrong reason);
- the **offset** to the selected source: the median of (this source - the selected one's
  latest value) over this one's new values (m).

Thresholds, and why:

- **Noise** (:data:`NOISE_FAIL_SHARE`): the missions are judged on a depth band of
  :data:`gcs.control.metrics.DEPTH_BAND_M` (2 cm). The controller holds the *measured* depth,
  so the true depth wanders by the measurement's noise: 3 sigma (99.7 % of the readings)
  should fit well inside the band, in half of it, leaving the other half to the tracking
  error itself; above that (sigma > 3.3 mm) the check warns. When 3 sigma fills the whole
  band (sigma > 6.7 mm) the band cannot be held on that source at all: the check fails.
  (Half the band as the failing line would leave ArduPilot's stock SITL Bar30, ±4 mm uniform
  = 2.3 mm sigma, too little margin for the scatter of 16 values.)
  Either way it names the quietest other source present (at most half the noise) and the
  ``--set`` that selects it.
- **New values** (:func:`needed_hz`): the differentiator path differentiates each new value,
  so it needs one every other control step (half the loop rate); the Kalman filter predicts
  between readings and needs two per ``safety.depth_stale_s`` (the signal line's least
  rate). Fewer new values than that while the messages come faster (:data:`SENSOR_LIMITED`:
  the sensor, not the stream, is the limit; a slow stream, or one another station changed
  during the window, is the signal line's) warns. A quantised source (GLOBAL_POSITION_INT in mm)
  whose values stay within one step is not judged: still and quiet look like repeats there.
  No new value at all in a window of messages warns (a sensor that repeats a stuck value;
  in flight ``safety.depth_frozen_s`` ends heave control on it).
- **Offset** (:data:`OFFSET_WARN_M`): sources that disagree by more than 5 cm (beyond what
  their noise explains) warn: the profile's depths mean different water on each (the
  simulator's LOCAL_POSITION_NED sits 2 cm off, the EKF origin against home).
"""

from __future__ import annotations

import bisect
import math
import statistics
from dataclasses import dataclass

import numpy as np

from gcs.control.metrics import DEPTH_BAND_M
from gcs.preflight.checks import Check, DepthSeries, Observation
from gcs.profile import Profile

__all__ = ["SourceStats", "measure", "offset_m", "needed_hz", "depth_sensor", "NOISE_FAIL_SHARE", "OFFSET_WARN_M"]

#: 3 sigma of the selected source's noise above this share of the depth band fails
NOISE_FAIL_SHARE = 1.0
#: ... above this share warns
NOISE_WARN_SHARE = 0.5
#: a source whose new values come slower than this share of its messages is limited by the sensor
SENSOR_LIMITED = 0.6
#: sources further apart than this (m, beyond their noise) warn
OFFSET_WARN_M = 0.05
#: the degree of the trend taken out before the noise is measured: 2, because a disarmed
#: vehicle rises or sinks on its net buoyancy, accelerating; a line leaves that parabola in
#: the "noise" (measured on the simulator: 6.7 mm after a line for 0.35 mm of noise)
TREND_DEGREE = 2
#: the sources that are an estimator's output (the EKF's depth): their error wanders slowly,
#: and only the whole window's trend leaves that wander in their noise
FILTERED = ("global_position_int", "local_position_ned")
#: second differences further than this from the median's sigma are a change of motion
CLIP_SIGMA = 4.0
#: new values needed to judge a source's noise
MIN_VALUES = 6
#: the step of a source's values (m): relative_alt is an integer of mm
RESOLUTION_M = {"global_position_int": 0.001}


@dataclass(frozen=True)
class SourceStats:
    """One depth source over the watch window (rates in Hz on the vehicle's clock, m)."""

    source: str
    messages: int
    new_values: int  #: values that differ from the message before (the first counts)
    message_hz: float
    new_hz: float
    noise_m: float  #: std of the new values, motion taken out (module docstring); nan below MIN_VALUES
    spread_m: float  #: largest minus smallest value

    def describe(self) -> str:
        noise = "noise not measured" if math.isnan(self.noise_m) else f"noise {_length(self.noise_m)}"
        return f"{self.source} {noise}, {self.new_hz:.0f} new values/s in {self.message_hz:.0f} Hz"


def _length(m: float) -> str:
    return f"{m * 100:.1f} cm" if abs(m) >= 0.01 else f"{m * 1000:.1f} mm"


def measure(series: DepthSeries) -> SourceStats:
    """Rates, new values and noise of one source's window (see the module docstring)."""
    t, z = series.t_s, series.depth_m
    n = len(t)
    new_t, new_z = [t[0]], [z[0]]
    for i in range(1, n):
        if z[i] != z[i - 1]:
            new_t.append(t[i])
            new_z.append(z[i])
    span = t[-1] - t[0]
    m = len(new_t)
    tt = np.asarray(new_t) - new_t[0]
    zz = np.asarray(new_z)
    noise = _detrended_std(tt, zz) if series.source in FILTERED else _difference_std(zz)
    return SourceStats(series.source, n, m, (n - 1) / span if span > 0 else 0.0,
                       (m - 1) / span if span > 0 else 0.0, noise, max(z) - min(z))


def _difference_std(z: np.ndarray) -> float:
    """White noise's standard deviation (m) from the second differences of successive values:
    ``z[i+1] - 2 z[i] + z[i-1]`` has variance ``6 sigma^2`` and no trace of a motion smoother
    than the sampling (an acceleration ``a`` leaves ``a dt^2``, 1 mm at 0.1 m/s^2 and 10 Hz).
    A change of motion (reaching the surface, a bump) is one or two large differences: those
    beyond :data:`CLIP_SIGMA` of a robust first guess (the median's) are left out."""
    if len(z) < MIN_VALUES:
        return math.nan
    d2 = z[2:] - 2.0 * z[1:-1] + z[:-2]
    guess = 1.4826 * float(np.median(np.abs(d2)))  # the MAD's sigma of the differences
    kept = d2[np.abs(d2) <= CLIP_SIGMA * guess] if guess > 0 else d2
    return float(math.sqrt(float(kept @ kept) / (6.0 * len(kept)))) if len(kept) else 0.0


def _detrended_std(t: np.ndarray, z: np.ndarray) -> float:
    """Standard deviation (m) of ``z`` about its least-squares polynomial of :data:`TREND_DEGREE`
    in ``t``; nan below :data:`MIN_VALUES` values."""
    if len(t) < MIN_VALUES or not t[-1] > t[0]:
        return math.nan
    resid = z - np.polyval(np.polyfit(t - t[0], z, TREND_DEGREE), t - t[0])
    return float(math.sqrt(float(resid @ resid) / (len(t) - TREND_DEGREE - 1)))


def offset_m(other: DepthSeries, ref: DepthSeries) -> tuple[float, int] | None:
    """Median of ``other`` minus ``ref``'s latest value at or before each of ``other``'s
    messages (m), and how many pairs; None without a pair."""
    diffs = []
    for ti, zi in zip(other.t_s, other.depth_m, strict=True):
        k = bisect.bisect_right(ref.t_s, ti) - 1
        if k >= 0:
            diffs.append(zi - ref.depth_m[k])
    return (statistics.median(diffs), len(diffs)) if diffs else None


def needed_hz(profile: Profile) -> float:
    """New depth values per second the profile's estimator needs (module docstring)."""
    half_loop = profile.loop.rate_hz / 2.0
    if profile.estimator.depth == "differentiator":
        return half_loop
    return min(half_loop, 2.0 / profile.safety.depth_stale_s)


def _select(source: str) -> str:
    return f"--set mission.depth_source={source} (or mission.depth_source: {source} in the profile)"


def depth_sensor(obs: Observation, profile: Profile) -> Check:
    """The selected depth source's noise, new-value rate and offset, against the profile's
    band and estimator, naming the better source present (module docstring)."""
    name = "depth sensor"
    sel = profile.mission.depth_source
    series = {src: s for src, s in obs.depth_series.items() if s.t_s}
    stats = {src: measure(s) for src, s in series.items()}
    others = sorted((st for src, st in stats.items() if src != sel),
                    key=lambda st: (math.isnan(st.noise_m), st.noise_m))
    listed = "; ".join(st.describe() for st in others)
    if "z" not in profile.controller.axes:
        return Check(name, "ok", f"depth not flown by this profile; {listed or 'no depth source'}")
    me = stats.get(sel)
    if me is None:
        return Check(name, "ok", f"no {sel} to measure (see its signal line); "
                     f"{listed or 'no other depth source either'}")
    also = f"; others: {listed}" if listed else ""
    measured = [st for st in others if not math.isnan(st.noise_m)]
    if math.isnan(me.noise_m):
        if me.messages >= MIN_VALUES and me.new_values <= 1 and sel not in RESOLUTION_M:
            return Check(name, "warn", f"{sel}: the same value in all {me.messages} messages: a stuck sensor, or "
                         f"one perfectly still{also}", "check the depth sensor before the dive"
                         + (f", or {_select(measured[0].source)}" if measured else ""))
        return Check(name, "ok", f"{sel}: {me.new_values} new values, too few to judge its noise{also}")
    band = DEPTH_BAND_M
    fail_sigma, warn_sigma = NOISE_FAIL_SHARE * band / 3.0, NOISE_WARN_SHARE * band / 3.0
    quieter = [st for st in measured if st.noise_m <= 0.5 * me.noise_m]
    three = (f"{sel}: noise {_length(me.noise_m)} ({me.new_values} new values): 3 sigma = "
             f"{_length(3.0 * me.noise_m)}")
    if me.noise_m > warn_sigma:
        share = "the whole" if me.noise_m > fail_sigma else "more than half"
        seen = f"{three}, {share} of the {band * 100:g} cm depth band the missions are judged on"
        if quieter:
            b = quieter[0]
            seen += f"; {b.source} is quieter ({_length(b.noise_m)}, {b.new_hz:.0f} new values/s)"
            action = _select(b.source)
            if b.noise_m > warn_sigma:
                action += f"; it too is above the {_length(warn_sigma)} this band needs: fix the depth sensor's noise"
        else:
            action = ("no quieter depth source is present: fix the depth sensor's noise (on ArduPilot's SITL, "
                      "SIM_BAR2_RND / SIM_BARO_RND)")
        return Check(name, "fail" if me.noise_m > fail_sigma else "warn", seen + also, action)
    need = needed_hz(profile)
    step = RESOLUTION_M.get(sel, 0.0)
    probe = obs.probes.get(sel.upper())
    judged = not (step > 0 and me.spread_m <= step + 1e-9) and not (probe is not None and probe.changed_under_us)
    if judged and me.new_hz < SENSOR_LIMITED * me.message_hz and me.new_hz < need:
        path = (f"the depth differentiator at {profile.loop.rate_hz:g} Hz needs {need:g}"
                if profile.estimator.depth == "differentiator" else f"the depth filter needs {need:g}")
        action = ("set estimator.depth: kalman (it predicts between readings)"
                  if profile.estimator.depth == "differentiator" else "check the depth sensor's update rate")
        faster = [st for st in measured if st.new_hz >= need and st.noise_m <= fail_sigma]
        if faster:
            action += f", or {_select(faster[0].source)}"
        return Check(name, "warn", f"{sel}: {me.new_hz:.1f} new values/s in {me.message_hz:.0f} Hz messages; "
                     f"{path}{also}", action)
    for st in others:
        off = offset_m(series[st.source], series[sel])
        if off is None:
            continue
        d, pairs = off
        noise = math.hypot(me.noise_m, 0.0 if math.isnan(st.noise_m) else st.noise_m)
        if abs(d) - 2.0 * noise / math.sqrt(pairs) > OFFSET_WARN_M:
            return Check(name, "warn", f"{st.source} reads {d * 100:+.1f} cm from {sel} (median of {pairs}){also}",
                         "the sources disagree: check each sensor's surface calibration (BARO<n>_GND_PRESS) and "
                         "which one the profile's depths are meant on")
    return Check(name, "ok", f"{sel}: noise {_length(me.noise_m)}, {me.new_hz:.0f} new values/s in "
                 f"{me.message_hz:.0f} Hz messages{also}")
