"""TBG (paper eq. 27-29, NOTES 1-2) against its closed forms."""

import math

import numpy as np
import pytest
from numpy.testing import assert_allclose

from gcs.control import TBGGain, TimeBaseGenerator, predicted_error_ratio


def test_boundary_conditions():
    g = TimeBaseGenerator(2.0, 7.0)
    assert g.xi(2.0) == 0.0
    assert_allclose(g.xi(7.0), 1.0, atol=1e-15)
    assert g.xi_dot(2.0) == 0.0 and g.xi_dot(7.0) == 0.0
    assert g.xi_ddot(2.0) == 0.0 and g.xi_ddot(7.0) == 0.0
    # clamped outside
    assert g.xi(0.0) == 0.0 and g.xi(100.0) == 1.0
    assert g.xi_dot(1.0) == 0.0 and g.xi_dot(8.0) == 0.0
    # symmetric: half way at the midpoint, peak rate 15/8 / T there
    assert_allclose(g.xi(4.5), 0.5, atol=1e-15)
    assert_allclose(g.xi_dot(4.5), 1.875 / 5.0, rtol=1e-12)


def test_derivatives_match_numerical():
    g = TimeBaseGenerator(-1.0, 3.0)
    h = 1e-6
    for t in np.linspace(-0.9, 2.9, 37):
        num_d = (g.xi(t + h) - g.xi(t - h)) / (2 * h)
        num_dd = (g.xi_dot(t + h) - g.xi_dot(t - h)) / (2 * h)
        assert_allclose(g.xi_dot(t), num_d, rtol=1e-6, atol=1e-9)
        assert_allclose(g.xi_ddot(t), num_dd, rtol=1e-6, atol=1e-8)


def test_tb_must_follow_t0():
    with pytest.raises(ValueError, match="tb must be > t0"):
        TimeBaseGenerator(5.0, 5.0)
    with pytest.raises(ValueError, match="tb must be > t0"):
        TimeBaseGenerator(5.0, 2.0)


def test_alpha_zero_at_ends_and_constant_after():
    g = TimeBaseGenerator(0.0, 5.0)
    k = TBGGain(alpha0=1.005, delta=0.001, alpha_c=[1, 2, 10, 4, 5, 6])
    assert_allclose(k.alpha(g, 0.0), 0.0, atol=0)
    assert_allclose(k.alpha(g, 5.0), 0.0, atol=1e-12)
    assert_allclose(k.alpha(g, 5.0 + 1e-9), [1, 2, 10, 4, 5, 6])
    assert k.alpha(g, 2.5).shape == (6,)


@pytest.mark.parametrize("T", [1.0, 5.0, 20.0])
def test_alpha_peak(T):
    g = TimeBaseGenerator(0.0, T)
    k = TBGGain(alpha0=1.005, delta=1e-3)
    ts = np.linspace(0.75 * T, T, 20001)  # the peak is late, near tb
    peak = max(k.alpha(g, t)[0] for t in ts)
    assert_allclose(peak, 32 * 1.005 / T, rtol=0.03)


def test_predicted_ratio_value():
    assert_allclose(predicted_error_ratio(1.005, 0.001), (0.001 / 1.001) ** 1.005, rtol=1e-14)
    assert 0.9e-3 < predicted_error_ratio(1.005, 0.001) < 1.0e-3


def _integrate_log_ratio(k, g, n=20000):
    # e_dot = -alpha(t) e  =>  ln(e(tb)/e(t0)) = -∫ alpha dt ; composite Simpson
    ts = np.linspace(g.t0, g.tb, 2 * n + 1)
    a = np.array([k.alpha(g, t)[0] for t in ts])
    h = ts[1] - ts[0]
    return -(h / 3) * (a[0] + a[-1] + 4 * a[1:-1:2].sum() + 2 * a[2:-1:2].sum())


@pytest.mark.parametrize("tb", [1.0, 2.5, 5.0, 10.0, 20.0])
def test_error_ratio_on_sliding_surface(tb):
    g = TimeBaseGenerator(3.0, 3.0 + tb)
    k = TBGGain(alpha0=1.005, delta=0.001)
    ratio = math.exp(_integrate_log_ratio(k, g))
    assert_allclose(ratio, predicted_error_ratio(1.005, 0.001), rtol=0.01)


def test_error_ratio_rk4_and_exact_trajectory():
    # independent check: RK4 on e_dot = -alpha(t) e against the closed form at every step
    g = TimeBaseGenerator(0.0, 5.0)
    k = TBGGain(alpha0=1.2, delta=0.01)
    e, h = 1.0, 1e-3
    f = lambda t, e: -k.alpha(g, t)[0] * e  # noqa: E731
    for i in range(5000):
        t = i * h
        k1 = f(t, e)
        k2 = f(t + h / 2, e + h / 2 * k1)
        k3 = f(t + h / 2, e + h / 2 * k2)
        k4 = f(t + h, e + h * k3)
        e += h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        if i % 500 == 499:
            exact = ((1 - g.xi(t + h) + 0.01) / 1.01) ** 1.2
            assert_allclose(e, exact, rtol=1e-3)
    assert_allclose(e, predicted_error_ratio(1.2, 0.01), rtol=1e-3)


def test_gain_validation():
    with pytest.raises(ValueError, match="delta must be > 0"):
        TBGGain(delta=0.0)
    with pytest.raises(ValueError, match="shape"):
        TBGGain(alpha_c=[1.0, 2.0])
