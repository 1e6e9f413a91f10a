"""The loop's float paths give the same floats as the array API they stand in for (the
allocator's pseudo-inverse products up to the last bit: numpy's BLAS may fuse multiply-adds
that Python's left-to-right sums do not)."""

import math

import numpy as np
import pytest

from gcs.control import (
    Allocator,
    Constant,
    EulerDifferentiator,
    LevantDifferentiator,
    Reference6,
    Sinusoid,
    T200Curve,
    Unwrapper,
    Waypoints,
    axis_commands,
    body_wrench,
)
from gcs.control.allocation import ARDUSUB_FACTORS, axis_command_list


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
    np.testing.assert_allclose(axis_commands(c), ref, rtol=1e-12, atol=1e-15)


@pytest.mark.parametrize("max_coef", [1.0, 0.8])
def test_coefficient_list_is_the_array_path(max_coef):
    # the same floats, scaled or not, through the dead band and past the curve's ends
    from gcs.control.kinematics import body_wrench_floats

    alloc = Allocator(max_coef=max_coef)
    rng = np.random.default_rng(11)
    for k in range(3000):
        tau = rng.normal(0.0, [1e-3, 0.5, 5.0, 60.0, 300.0][k % 5], 6)
        if k % 3 == 0:
            tau[rng.integers(0, 6, 2)] = 0.0
        eta = rng.normal(0.0, 0.5, 6)
        wrench = body_wrench_floats(eta.tolist(), tau.tolist())
        assert wrench == body_wrench(eta, tau).tolist()
        full = alloc.allocate(np.array(wrench))
        coef, sat = alloc.coefficient_list(wrench)
        np.testing.assert_allclose(coef, full.coefficients, rtol=1e-12, atol=1e-15)
        assert sat == full.saturated
        assert axis_command_list(coef) == axis_commands(np.array(coef)).tolist()
    nan = alloc.coefficient_list([math.nan, 0.0, 0.0, 0.0, 0.0, 0.0])[0]
    assert np.array_equal(nan, alloc.coefficients(np.array([math.nan, 0, 0, 0, 0, 0]))[0], equal_nan=True)


def test_coefficient_list_is_the_array_path_for_a_dense_b():
    b = np.random.default_rng(2).normal(size=(6, 6))
    alloc = Allocator(b)
    tau = [1.0, -2.0, 3.0, 0.5, -0.25, 0.125]
    coef, sat = alloc.coefficient_list(tau)
    ref, ref_sat = alloc.coefficients(np.array(tau))
    np.testing.assert_allclose(coef, ref, rtol=1e-12, atol=1e-15)
    assert sat == ref_sat


def test_coef_list_for_thrust_is_np_interp_s():
    curve = T200Curve.at_voltage(13.3)
    f = np.concatenate([np.linspace(-60.0, 60.0, 2001), curve._inv_f, [0.0, -0.0, 1e-12, -1e-12, math.inf, -math.inf]])
    assert curve.coef_list_for_thrust(f.tolist()) == curve.coef_for_thrust(f).tolist()
    assert [curve.coef_for_thrust(float(x)) for x in f] == curve.coef_for_thrust(f).tolist()
    assert math.isnan(curve.coef_list_for_thrust([math.nan])[0])


def test_reference_sample_floats_are_sample_s():
    ref = Reference6({"z": Sinusoid(0.5, 0.2, 20.0), "yaw": Waypoints([(0.0, 0.0), (5.0, 1.0)]), 3: Constant(0.1)})
    for t in np.linspace(-1.0, 30.0, 311).tolist():
        arrays = ref.sample(t)
        assert [a.tolist() for a in arrays] == list(ref.sample_floats(t))


def test_unwrapper_on_floats_is_its_0d_array_path_bit_for_bit():
    rng = np.random.default_rng(5)
    yaw = np.cumsum(rng.normal(0.0, 0.8, 500))  # many crossings of +-pi
    raw = (yaw + np.pi) % (2 * np.pi) - np.pi
    fast, ref = Unwrapper(), Unwrapper()
    for a in raw.tolist():
        out = fast.update(a)
        assert type(out) is float
        assert out == ref.update(np.array(a))  # a 0-d array takes angle_error's general path
