"""The loop's float paths give the same floats as the array API they stand in for."""

import numpy as np
import pytest

from gcs.control import Allocator, EulerDifferentiator, LevantDifferentiator, Unwrapper, axis_commands
from gcs.control.allocation import ARDUSUB_FACTORS


def _samples(n, steps=200, seed=3):
    rng = np.random.default_rng(seed)
    t = np.cumsum(rng.uniform(0.005, 0.03, steps))
    t[50] = t[49]  # a repeated stamp: ignored by both paths
    f = np.cumsum(rng.normal(0.0, 0.05, (steps, n)), axis=0)
    return t, f


@pytest.mark.parametrize("make", [lambda: LevantDifferentiator(n=3, lipschitz=[1.0, 2.0, 0.5]),
                                  lambda: EulerDifferentiator(n=3, tau_lp_s=[0.0, 0.1, 0.3])])
def test_derivative_is_update_s_derivative_bit_for_bit(make):
    a, b = make(), make()
    t, f = _samples(3)
    for tk, fk in zip(t, f, strict=True):
        _, d = a.update(tk, fk)
        assert b.derivative(float(tk), fk.tolist()) == d.tolist()


def test_derivative_refuses_a_sample_of_the_wrong_size():
    with pytest.raises(ValueError, match="3 values"):
        LevantDifferentiator(n=3).derivative(0.0, [1.0, 2.0])


def test_coefficients_are_allocate_s_and_axis_commands_clip_like_numpy():
    alloc = Allocator(max_coef=0.8)
    rng = np.random.default_rng(5)
    for tau in rng.normal(0.0, 60.0, (100, 6)):
        full = alloc.allocate(tau)
        coef, sat = alloc.coefficients(tau)
        assert coef.tolist() == full.coefficients.tolist() and sat == full.saturated
    c = np.array([0.9, -0.9, 0.9, -0.9, 1.0, np.nan])
    ref = np.linalg.pinv(ARDUSUB_FACTORS) @ c  # the array form the float clip replaced
    ref[1] = 0.0
    ref = np.minimum(np.maximum(ref, -1.0), 1.0)
    np.testing.assert_array_equal(axis_commands(c), ref)


def test_unwrapper_on_floats_is_its_0d_array_path_bit_for_bit():
    rng = np.random.default_rng(5)
    yaw = np.cumsum(rng.normal(0.0, 0.8, 500))  # many crossings of +-pi
    raw = (yaw + np.pi) % (2 * np.pi) - np.pi
    fast, ref = Unwrapper(), Unwrapper()
    for a in raw.tolist():
        out = fast.update(a)
        assert type(out) is float
        assert out == ref.update(np.array(a))  # a 0-d array takes angle_error's general path
