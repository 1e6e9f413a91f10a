"""gcs.study.verdict against closed forms, and against metrics.json on a real dry run."""

from __future__ import annotations

import asyncio
import json
import math

import numpy as np
import pytest

from gcs.study.verdict import BAND, judge_axis, judge_run

DT = 0.02
T = np.arange(0.0, 60.0, DT)


def test_constant_error_rmse_and_max():
    v = judge_axis(T, np.full(T.shape, 0.01), 0.0, 5.0, BAND["depth"], 0.005)
    assert v.rmse == pytest.approx(0.01)
    assert v.max_after == pytest.approx(0.01)
    assert v.in_band_from_s == pytest.approx(0.0)
    assert v.half_ratio == pytest.approx(1.0)
    assert not v.cycle


def test_band_entry_of_a_linear_decay():
    # e = 0.1 (1 - t / 10) for t < 10, then 0: |e| <= 0.02 from t = 8 s on
    e = np.maximum(0.1 * (1.0 - T / 10.0), 0.0)
    v = judge_axis(T, e, 0.0, 5.0, 0.02, 0.005)
    assert v.in_band_from_s == pytest.approx(8.0, abs=DT)
    assert v.in_band_by(8.0 + DT)
    assert not v.in_band_by(7.0)
    assert v.half_ratio == pytest.approx(0.75)  # e(2.5) / e(0)


def test_exponential_half_ratio_and_window():
    a = 0.3
    e = 0.2 * np.exp(-a * (T - 2.0))
    e[T < 2.0] = 0.2
    v = judge_axis(T, e, 2.0, 5.0, 0.02, 0.005)
    assert v.half_ratio == pytest.approx(math.exp(-a * 2.5), rel=1e-3)
    after = T >= 7.0
    assert v.rmse == pytest.approx(float(np.sqrt(np.mean(e[after] ** 2))))
    assert v.max_after == pytest.approx(0.2 * math.exp(-a * 5.5), rel=1e-2)  # from 1.1 t_b


def test_error_that_ends_outside_never_settles():
    e = np.zeros(T.shape)
    e[-1] = 0.05
    assert judge_axis(T, e, 0.0, 5.0, 0.02, 0.005).in_band_from_s is None


def test_a_periodic_oscillation_is_a_cycle_and_noise_is_not():
    cyc = 0.01 * np.sin(2 * math.pi * 0.62 * T)
    v = judge_axis(T, cyc, 0.0, 5.0, 0.02, 0.005)
    assert v.cycle
    assert v.osc.freq_hz == pytest.approx(0.62, abs=0.05)
    noise = np.random.default_rng(0).normal(0.0, 0.01, T.shape)
    assert not judge_axis(T, noise, 0.0, 5.0, 0.02, 0.005).cycle


def test_judge_run_agrees_with_metrics_json(tmp_path):
    from gcs.profile import load_profile
    from gcs.runtime.runner import dry_run_async

    profile = load_profile("profiles/tuned-smcft-50hz.yaml", {"mission.duration_s": 20})
    result = asyncio.run(dry_run_async(profile, tmp_path, seed=0))
    m = json.loads((result.run_dir / "metrics.json").read_text())
    v = judge_run(result.run_dir)
    assert v.t_b_s == 5.0
    assert v.depth.rmse == pytest.approx(m["axes"]["depth"]["rmse_m"], rel=0.02)
    assert math.degrees(v.yaw.rmse) == pytest.approx(m["axes"]["yaw"]["rmse_deg"], rel=0.02)
    assert v.depth.in_band_by(1.1 * 5.0) and v.yaw.in_band_by(1.1 * 5.0)
