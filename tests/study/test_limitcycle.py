"""The limit-cycle detector: a periodic oscillation above the threshold is one; noise, a slow
tracking error or a small oscillation are not."""

from __future__ import annotations

import numpy as np

from gcs.study.limitcycle import OSC_RMS, is_limit_cycle, oscillation

DT = 0.1  # s, the 10 Hz loop
T = np.arange(0, 55, DT)


def test_a_periodic_oscillation_above_the_threshold_is_a_limit_cycle():
    err = 0.02 * np.sin(2 * np.pi * 1.0 * T)  # 2 cm at 1 Hz: two whole periods in the 2 s mean
    o = oscillation(err, DT)
    assert abs(o.freq_hz - 1.0) < 0.05
    assert 0.0135 < o.rms < 0.0148  # 2 cm / sqrt(2)
    assert is_limit_cycle(o, OSC_RMS["depth"])


def test_the_same_oscillation_below_the_threshold_is_not():
    o = oscillation(0.004 * np.sin(2 * np.pi * 0.8 * T), DT)
    assert o.share > 0.9 and not is_limit_cycle(o, OSC_RMS["depth"])


def test_broadband_noise_is_not_a_limit_cycle_even_when_large():
    rng = np.random.default_rng(0)
    o = oscillation(rng.normal(0, 0.02, T.size), DT)
    assert o.rms > OSC_RMS["depth"]
    assert not is_limit_cycle(o, OSC_RMS["depth"])


def test_a_slow_tracking_error_is_detrended_away():
    err = 0.05 * np.sin(2 * np.pi * T / 20.0)  # 5 cm at the reference's 20 s period
    o = oscillation(err, DT)
    assert o.rms < OSC_RMS["depth"]
    assert not is_limit_cycle(o, OSC_RMS["depth"])


def test_too_few_samples_give_no_verdict():
    assert oscillation(np.ones(10), DT).rms == 0.0
