"""The depth readings' innovation monitor on known innovation sequences."""

from __future__ import annotations

import math

import numpy as np
import pytest

from gcs.control.depth_health import DepthHealth


def test_a_sensor_as_modelled_never_trips():
    h = DepthHealth()
    q = np.random.default_rng(0).standard_normal(20000)
    assert all(h.judge(0.003 * v, 0.003**2) for v in q)
    assert h.fault is None and h.rejected == 0


def test_one_spike_is_not_used_and_is_no_fault():
    h = DepthHealth()
    q = np.random.default_rng(1).standard_normal(100)
    used = [h.judge(0.003 * v, 0.003**2) for v in q[:50]]
    assert not h.judge(0.3, 0.003**2)  # 100 sigma
    used += [h.judge(0.003 * v, 0.003**2) for v in q[50:]]
    assert all(used) and h.fault is None and h.rejected == 1


def test_a_run_of_agreeing_spikes_is_a_jump_and_of_mixed_ones_noise():
    jump = DepthHealth()
    assert [jump.judge(0.1 + 0.001 * k, 1e-5) for k in range(3)] == [False, False, True]
    assert jump.fault == "depth jumped (+10 cm, 3 readings in a row)"
    noisy = DepthHealth()
    for v in (0.1, -0.12, 0.09):
        noisy.judge(v, 1e-5)
    assert noisy.fault is not None and noisy.fault.startswith("depth noisy (3 readings in a row")


def test_a_run_is_judged_on_the_sigma_at_its_start():
    """A Kalman filter without readings grows its prediction variance: the third reading of a
    10 cm jump is 'only' 2 sigma off by then, but still a jump from where the run began."""
    h = DepthHealth()
    assert not h.judge(0.10, 1e-5) and not h.judge(0.10, 4e-4)
    h.judge(0.10, 2.5e-3)
    assert h.fault is not None and h.fault.startswith("depth jumped")


def test_noise_five_times_the_model_trips_within_its_window_and_the_fault_holds():
    h = DepthHealth(window=20, noisy_ratio=4.0, spike_sigma=math.inf)
    q = np.random.default_rng(2).standard_normal(40)
    n = next(k for k, v in enumerate(q) if (h.judge(5.0 * 0.003 * v, 0.003**2), h.fault)[1] is not None)
    assert n == 19  # the first full window
    assert h.fault is not None and "over 20 readings" in h.fault
    fault = h.fault
    assert h.judge(1.0, 1e-6) and h.fault == fault  # held; every reading used from then on


def test_frequent_isolated_spikes_make_a_noisy_sensor():
    h = DepthHealth()
    for k in range(40):
        h.judge(0.3 if k % 3 == 0 else 0.0, 1e-5)
    assert h.fault is not None and h.fault.startswith("depth noisy (innovations")


@pytest.mark.parametrize("kw", [{"window": 1}, {"spike_run": 0}, {"noisy_ratio": 0.0}])
def test_bad_limits_are_refused(kw):
    with pytest.raises(ValueError):
        DepthHealth(**kw)
