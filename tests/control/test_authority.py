"""The axis fit (gcs.control.authority) against plants whose parameters are known."""

from __future__ import annotations

import math

import numpy as np
import pytest

from gcs.control.authority import NotExcited, fit_axis
from gcs.control.feasibility import AxisModel

RATE_HZ = 50.0


def _fly(model: AxisModel, delay_s: float, *, seconds: float = 60.0, amp: float = 1.5, noise: float = 0.002,
         seed: int = 0) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """A multisine demand held between 50 Hz steps, applied ``delay_s`` late to ``model``
    (fine explicit steps), the rate sampled at each step with white noise (rad/s)."""
    rng = np.random.default_rng(seed)
    t = np.arange(0.0, seconds, 1.0 / RATE_HZ)
    freqs = (0.05, 0.13, 0.31, 0.7, 1.3)
    tau = amp * sum(np.sin(2 * math.pi * f * t + k) for k, f in enumerate(freqs)) / len(freqs) ** 0.5
    sub = 100
    h = 1.0 / RATE_HZ / sub
    w, rate = 0.0, np.empty_like(t)
    for i, ti in enumerate(t):
        rate[i] = w
        for j in range(sub):
            s = ti + j * h - delay_s
            k = int(math.floor(s * RATE_HZ + 1e-9))
            u = tau[k] if k >= 0 else 0.0
            w += h * (u - model.linear_damping * w - model.quadratic_damping * abs(w) * w - model.hold) / model.inertia
    return t, tau, rate + rng.normal(0.0, noise, rate.shape)


PLANT = AxisModel("heading", inertia=0.3, linear_damping=0.1, quadratic_damping=2.0, hold=0.05, unit="N·m")


def test_the_fit_recovers_a_known_plant_its_dead_time_and_brackets_the_truth():
    t, tau, rate = _fly(PLANT, 0.04)
    f = fit_axis(t, tau, rate, name="heading", unit="N·m")
    m = f.model
    got_true = ((m.inertia, PLANT.inertia), (m.linear_damping, PLANT.linear_damping),
                (m.quadratic_damping, PLANT.quadratic_damping), (m.hold, PLANT.hold))
    for (got, true), se in zip(got_true, f.stderr, strict=True):
        assert got == pytest.approx(true, rel=0.05, abs=0.01), (got, true)
        assert abs(got - true) <= 4 * se + 0.005, (got, true, se)  # the interval means what it says
    assert f.delay_s == pytest.approx(0.04, abs=0.011)
    assert f.r2 > 0.99 and f.windows >= 250


def test_a_dead_time_of_zero_or_longer_is_found_too():
    for d in (0.0, 0.12):
        t, tau, rate = _fly(PLANT, d, seconds=40.0)
        assert fit_axis(t, tau, rate, name="heading", unit="N·m").delay_s == pytest.approx(d, abs=0.011)


def test_damping_never_comes_out_negative():
    pure_quadratic = AxisModel("heading", inertia=0.3, linear_damping=0.0, quadratic_damping=2.0, unit="N·m")
    t, tau, rate = _fly(pure_quadratic, 0.02, noise=0.01, seed=3)
    m = fit_axis(t, tau, rate, name="heading", unit="N·m").model
    assert m.linear_damping >= 0.0 and m.quadratic_damping == pytest.approx(2.0, rel=0.1)


def test_steps_marked_invalid_are_left_out():
    t, tau, rate = _fly(PLANT, 0.04)
    bad = (t > 20.0) & (t < 25.0)
    tau_corrupt = np.where(bad, 50.0, tau)  # e.g. a saturated or neutral stretch: the demand was not delivered
    f = fit_axis(t, tau_corrupt, rate, name="heading", unit="N·m", valid=~bad)
    assert f.model.quadratic_damping == pytest.approx(PLANT.quadratic_damping, rel=0.05)
    with pytest.raises(NotExcited):  # the same data without the mask is no model of anything
        fit_axis(t, tau_corrupt, rate, name="heading", unit="N·m")


def test_a_flight_that_hardly_turned_is_not_excited():
    still = AxisModel("heading", inertia=0.3, linear_damping=0.1, quadratic_damping=2.0, unit="N·m")
    t, tau, rate = _fly(still, 0.04, amp=0.001)  # ~0.01 rad/s: under a degree a second
    with pytest.raises(NotExcited, match="peak rate"):
        fit_axis(t, tau, rate, name="heading", unit="N·m")


def test_a_demand_unrelated_to_the_motion_is_refused():
    t, tau, rate = _fly(PLANT, 0.04)
    with pytest.raises(NotExcited, match="explains"):
        fit_axis(t, np.random.default_rng(1).permutation(tau), rate, name="heading", unit="N·m")


def test_bad_arguments_are_errors():
    t = np.arange(0.0, 1.0, 0.02)
    with pytest.raises(ValueError, match="one length"):
        fit_axis(t, t[:-1], t, name="heading", unit="N·m")
    with pytest.raises(ValueError, match="increasing"):
        fit_axis(t[::-1], t, t + 1.0, name="heading", unit="N·m")
