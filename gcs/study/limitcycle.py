"""A limit-cycle detector for one axis' tracking error (pure: arrays in, verdict out).

Judged on the samples after the RMSE window opens (t_b for SMC-FT): the error is detrended
by its own 2 s moving mean (the reference's 20 s sinusoid and a slow tracking error go; an
oscillation above ~0.5 Hz stays); a limit cycle is called when that oscillatory part has an
RMS above ``osc_rms`` (0.5 cm / 0.5 deg by default, a quarter of the 2 cm / 2 deg bands)
and one spectral line (+-0.1 Hz) holds more than :data:`PEAK_SHARE` of its power (a
periodic oscillation, not broadband sensor noise). ``benchmarks/plant_variation.py`` and
``gcs tune`` (a cycling run scores worst) use this one detector.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

__all__ = ["OSC_RMS", "PEAK_SHARE", "Oscillation", "oscillation", "is_limit_cycle"]

#: Oscillation RMS above which a periodic oscillation is a limit cycle: m (depth), rad (heading).
OSC_RMS = {"depth": 0.005, "yaw": math.radians(0.5)}
#: Share of the oscillation's power in one +-0.1 Hz line to call it periodic.
PEAK_SHARE = 0.3
_DETREND_S = 2.0  #: moving-mean window, s
_SLOW_HZ = 0.3  #: what the moving mean leaves of slow content is ignored below this, Hz


@dataclass(frozen=True)
class Oscillation:
    """The oscillatory part of an error: RMS (units of the error), the frequency of its
    strongest spectral line (Hz) and that line's share of the power (0-1)."""

    rms: float
    freq_hz: float
    share: float


def oscillation(err: ArrayLike, dt_s: float) -> Oscillation:
    """The oscillation in ``err`` (evenly sampled every ``dt_s`` s) minus its 2 s moving mean;
    all zero for fewer than four windows of samples."""
    e = np.asarray(err, dtype=float)
    e = e[np.isfinite(e)]
    n = max(1, int(round(_DETREND_S / dt_s)))
    if e.size < 4 * n:
        return Oscillation(0.0, 0.0, 0.0)
    osc = (e - np.convolve(e, np.ones(n) / n, mode="same"))[n:-n]  # edges: the mean is one-sided
    rms = float(np.sqrt(np.mean(osc * osc)))
    power = np.abs(np.fft.rfft(osc * np.hanning(osc.size))) ** 2
    freq = np.fft.rfftfreq(osc.size, dt_s)
    power[freq < _SLOW_HZ] = 0.0
    total = float(power.sum())
    if total <= 0.0:
        return Oscillation(rms, 0.0, 0.0)
    k = int(np.argmax(power))
    line = float(power[np.abs(freq - freq[k]) <= 0.1].sum())
    return Oscillation(rms, float(freq[k]), line / total)


def is_limit_cycle(osc: Oscillation, osc_rms: float) -> bool:
    """True when the oscillation is both large (RMS > ``osc_rms``) and periodic."""
    return osc.rms > osc_rms and osc.share > PEAK_SHARE
