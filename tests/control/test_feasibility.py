"""t_b feasibility (gcs.control.feasibility) against closed forms of the TBG's motion.

With alpha0 = 1 the error on the sliding surface is e0 (1 - xi + delta) / (1 + delta), so
e_dot = -e0 xi_dot / (1 + delta) and e_ddot = -e0 xi_ddot / (1 + delta), whose peaks are
closed forms of the quintic (eq. 27-28): max |xi'| = 30/16 = 1.875 at s = 1/2 and
max |xi''| = 60 * max |s (1 - s)(1 - 2 s)| = 60 / (3 sqrt 12) = 10 / sqrt 3 at
s = 1/2 -+ 1/sqrt 12.
"""

import math

import numpy as np
import pytest
from numpy.testing import assert_allclose

from gcs.control import (
    WU2018_HEAVE,
    WU2018_YAW,
    AxisModel,
    Constant,
    ReferenceBound,
    Sinusoid,
    TBGGain,
    TimeBaseGenerator,
    check_initial_error,
    max_reachable_error,
    min_feasible_tb,
    peak_demand,
)
from gcs.control.feasibility import PAPER_YAW_REFERENCE, surface_error

XI1 = 1.875  # max xi'(s)
XI2 = 10.0 / math.sqrt(3.0)  # max |xi''(s)|
DELTA = 0.001
C = 1.0 / (1.0 + DELTA)
TINY = 1e-12  # an inertia that does not count next to the damping


def _only(inertia: float = TINY, d_l: float = 0.0, d_q: float = 0.0, hold: float = 0.0) -> AxisModel:
    return AxisModel("heading", inertia=inertia, linear_damping=d_l, quadratic_damping=d_q, hold=hold, unit="N·m")


def test_surface_error_is_the_tbg_solution_of_the_sliding_surface():
    """e follows e0 ((1 - xi + delta)/(1 + delta))^alpha0 and satisfies e_dot = -alpha(t) e
    with the controller's own alpha(t) (eq. 29); e_ddot is the derivative of e_dot."""
    e0, t0, tb, a0 = 1.3, 2.0, 5.0, 1.005
    tbg = TimeBaseGenerator(t0, t0 + tb)
    gain = TBGGain(alpha0=a0, delta=DELTA)
    h = 1e-6
    for t in np.linspace(t0 + 0.05, t0 + tb - 0.05, 23):
        e, e_dot, e_ddot = surface_error(t, e0, t0, tb, alpha0=a0, delta=DELTA)
        assert_allclose(e, e0 * ((1 - tbg.xi(t) + DELTA) * C) ** a0, rtol=1e-12)
        assert_allclose(e_dot, -gain.alpha(tbg, t)[5] * e, rtol=1e-9, atol=1e-15)
        num = (surface_error(t + h, e0, t0, tb, alpha0=a0, delta=DELTA)[1]
               - surface_error(t - h, e0, t0, tb, alpha0=a0, delta=DELTA)[1]) / (2 * h)
        assert_allclose(e_ddot, num, rtol=1e-5, atol=1e-9)
    assert surface_error(t0 - 1, e0, t0, tb) == (e0, 0.0, 0.0)
    e_end, d_end, dd_end = surface_error(t0 + tb + 3, e0, t0, tb)
    assert_allclose(e_end, e0 * (DELTA * C) ** 1.005, rtol=1e-12)
    assert d_end == 0.0 and dd_end == 0.0


def test_zero_error_needs_no_torque_and_small_errors_little():
    assert peak_demand(0.0, 5.0, WU2018_YAW) == 0.0
    assert peak_demand(1e-9, 5.0, WU2018_YAW) < 1e-9
    assert peak_demand(1e-6, 5.0, WU2018_YAW) > 0.0
    # depth: at rest the thrusters still hold the 2 N of net buoyancy
    assert_allclose(peak_demand(0.0, 5.0, WU2018_HEAVE), 2.0, rtol=1e-12)


@pytest.mark.parametrize("alpha0", [1.0, 1.005, 1.2])
def test_doubling_tb_without_damping_divides_the_demand_by_four(alpha0):
    m = AxisModel("depth", inertia=26.07, linear_damping=0.0, quadratic_damping=0.0)
    for e0 in (0.1, -0.7, 3.0):
        p5 = peak_demand(e0, 5.0, m, alpha0=alpha0)
        assert_allclose(peak_demand(e0, 10.0, m, alpha0=alpha0), p5 / 4.0, rtol=1e-9)
        assert_allclose(peak_demand(2 * e0, 5.0, m, alpha0=alpha0), 2 * p5, rtol=1e-9)


def test_a_case_by_hand():
    """Yaw inertia only (Wu 2018: M = 0.16 + 0.12 = 0.28 kg m^2), 90 deg, t_b = 5 s, alpha0 = 1:
    peak = M e0 (10/sqrt 3) / (t_b^2 (1 + delta)) = 0.28 * 1.570796 * 5.773503 / 25 / 1.001
    = 0.101471 N·m. Damping alone: linear 0.07 * 1.570796 * 1.875 / 5 / 1.001 = 0.041192 N·m,
    quadratic 1.55 * (1.570796 * 1.875 / 5 / 1.001)^2 = 0.536742 N·m (both at s = 1/2)."""
    e0 = math.pi / 2
    assert_allclose(peak_demand(e0, 5.0, _only(inertia=0.28), alpha0=1.0), 0.101471, atol=1e-6)
    assert_allclose(peak_demand(e0, 5.0, _only(d_l=0.07), alpha0=1.0), 0.041192, atol=1e-6)
    assert_allclose(peak_demand(e0, 5.0, _only(d_q=1.55), alpha0=1.0), 0.536742, atol=1e-6)
    # the same in closed form for other figures
    assert_allclose(peak_demand(0.4, 2.5, _only(inertia=3.0), alpha0=1.0), 3.0 * 0.4 * XI2 * C / 2.5**2, rtol=1e-9)
    assert_allclose(peak_demand(0.4, 2.5, _only(d_q=7.0), alpha0=1.0), 7.0 * (0.4 * XI1 * C / 2.5) ** 2, rtol=1e-9)


def test_the_nominal_yaw_demand_lies_between_its_closed_form_bounds():
    """All terms of the accelerating half add, so the peak lies between the damping's value at
    s = 1/2 (0.041192 + 0.536742 = 0.577934) and the sum of the three peaks (0.679405)."""
    p = peak_demand(math.pi / 2, 5.0, WU2018_YAW, alpha0=1.0)
    assert 0.577934 < p < 0.679405
    assert WU2018_YAW.inertia == pytest.approx(0.28) and WU2018_HEAVE.inertia == pytest.approx(26.07)


def test_reference_motion_and_buoyancy_add_their_worst_case():
    """e0 = 0: the demand is the reference's own, M a + D_l v + D_q v^2 + |hold|."""
    m = _only(inertia=2.0, d_l=3.0, d_q=5.0, hold=-1.5)
    ref = ReferenceBound(velocity=0.2, acceleration=0.1)
    assert_allclose(peak_demand(0.0, 5.0, m, reference=ref), 2.0 * 0.1 + 3.0 * 0.2 + 5.0 * 0.04 + 1.5, rtol=1e-12)
    w = 2 * math.pi / 20
    paper = ReferenceBound.sinusoid(math.radians(30), 20.0)
    assert_allclose((paper.velocity, paper.acceleration), (math.radians(30) * w, math.radians(30) * w * w))
    assert peak_demand(1.0, 5.0, WU2018_YAW, reference=paper) > peak_demand(1.0, 5.0, WU2018_YAW)
    # sampled from the app's own trajectory: a whole period gives the sinusoid's bound...
    sine = Sinusoid(offset=4.712, amplitude=math.radians(30), period_s=20.0)
    whole = ReferenceBound.over(sine, 0.0, 20.0)
    assert_allclose((whole.velocity, whole.acceleration), (paper.velocity, paper.acceleration), rtol=1e-5)
    # ...the first 5 s only its start: |v| = A w cos(w t) is largest at t = 0, |a| = A w^2 sin at t = 5 s
    first = ReferenceBound.over(sine, 0.0, 5.0)
    assert_allclose((first.velocity, first.acceleration), (paper.velocity, paper.acceleration * math.sin(w * 5)),
                    rtol=1e-9)
    assert ReferenceBound.over(Constant(0.5), 0.0, 5.0) == ReferenceBound()


def test_buoyancy_makes_depth_asymmetric_by_twice_the_hold():
    """B - W = 2 N holds down: going deeper (e0 < 0) needs the accelerating push plus 2 N,
    rising (e0 > 0) the same push minus 2 N, when that push dominates the braking."""
    up = peak_demand(1.0, 5.0, WU2018_HEAVE)
    down = peak_demand(-1.0, 5.0, WU2018_HEAVE)
    assert_allclose(down - up, 4.0, rtol=1e-9)
    assert max_reachable_error(5.0, 64.0, WU2018_HEAVE, sign=-1.0) < max_reachable_error(5.0, 64.0, WU2018_HEAVE,
                                                                                         sign=1.0)


@pytest.mark.parametrize(("model", "limit", "ref"), [
    (WU2018_YAW, 16.0, ReferenceBound()), (WU2018_YAW, 8.0, PAPER_YAW_REFERENCE),
    (WU2018_HEAVE, 64.0, ReferenceBound(0.08, 0.025)), (WU2018_HEAVE, 8.0, ReferenceBound())])
def test_the_reachable_limit_demands_exactly_the_limit(model, limit, ref):
    for tb in (1.0, 2.5, 5.0, 20.0):
        for sign in (1.0, -1.0):
            e_max = max_reachable_error(tb, limit, model, reference=ref, sign=sign)
            assert 0 < e_max < math.inf
            assert_allclose(peak_demand(sign * e_max, tb, model, reference=ref), limit, atol=1e-6)
            assert peak_demand(sign * e_max * 1.001, tb, model, reference=ref) > limit
            # and back: the smallest t_b for that error is this t_b
            assert_allclose(min_feasible_tb(sign * e_max, limit, model, reference=ref), tb, rtol=1e-6)
        e_both = max_reachable_error(tb, limit, model, reference=ref)
        assert e_both == min(max_reachable_error(tb, limit, model, reference=ref, sign=s) for s in (1.0, -1.0))


def test_monotone_in_the_error_and_in_tb():
    errors = np.linspace(0.0, 4.0, 41)
    for model in (WU2018_YAW, WU2018_HEAVE):
        for tb in (1.0, 5.0):
            for sign in (1.0, -1.0):
                peaks = [peak_demand(sign * e, tb, model) for e in errors]
                assert np.all(np.diff(peaks) > 0)
        by_tb = [peak_demand(1.0, tb, model) for tb in np.geomspace(0.5, 40.0, 25)]
        assert np.all(np.diff(by_tb) < 0)
    reach = [max_reachable_error(tb, 16.0, WU2018_YAW) for tb in (0.5, 1.0, 2.5, 5.0, 10.0)]
    assert np.all(np.diff(reach) > 0)
    tbs = [min_feasible_tb(e, 8.0, WU2018_YAW) for e in (0.5, 1.0, 2.0, math.pi)]
    assert np.all(np.diff(tbs) > 0)


def test_unlimited_and_hopeless_limits():
    assert max_reachable_error(5.0, math.inf, WU2018_YAW) == math.inf
    assert min_feasible_tb(3.0, math.inf, WU2018_YAW) == 0.0
    assert min_feasible_tb(0.0, 1.0, WU2018_YAW) == 0.0
    # the paper's heading sinusoid alone needs 0.28 a + 0.07 v + 1.55 v^2 ~ 0.068 N·m
    assert max_reachable_error(5.0, 0.05, WU2018_YAW, reference=PAPER_YAW_REFERENCE) == 0.0
    assert min_feasible_tb(0.1, 0.05, WU2018_YAW, reference=PAPER_YAW_REFERENCE) == math.inf


def test_check_feasible_heading():
    f = check_initial_error("yaw", math.radians(90), 5.0, 20.0)
    assert f.feasible and f.limit == pytest.approx(16.0)
    assert f.peak_demand == pytest.approx(peak_demand(math.pi / 2, 5.0, WU2018_YAW), rel=1e-12)
    assert f.min_feasible_tb_s < 5.0 < math.inf and f.max_reachable_e0 > math.pi / 2
    assert f.message.startswith("heading error 90° reachable by t_b = 5 s: needs 0.587 N·m of 16")
    assert check_initial_error("heading", -math.pi, 5.0, 20.0).feasible


def test_check_infeasible_tells_the_smallest_tb_rounded_up():
    f = check_initial_error("yaw", math.pi, 1.0, 10.0)
    assert not f.feasible and f.peak_demand > f.limit == pytest.approx(8.0)
    assert 0 < f.max_reachable_e0 < math.pi
    needed = math.ceil(f.min_feasible_tb_s * 10) / 10
    assert f.message.startswith(f"heading error 180° needs t_b >= {needed:.1f} s (yaw tau_limit 10 N·m, 80% usable); "
                                "t_b = 1 s is infeasible (it reaches ")
    assert f"(it reaches {math.floor(math.degrees(f.max_reachable_e0))}° at most)" in f.message
    assert "turn towards the reference first" in f.message
    assert check_initial_error("yaw", math.pi, needed, 10.0).feasible
    assert not check_initial_error("yaw", math.pi, needed - 0.1, 10.0).feasible
    d = check_initial_error("depth", -2.0, 2.5, 80.0)
    assert not d.feasible and d.message.startswith("depth error 2.00 m needs t_b >= ")
    assert f"(it reaches {math.floor(d.max_reachable_e0 * 100) / 100:.2f} m at most)" in d.message


def test_check_margin_unlimited_and_hopeless():
    e0 = math.pi
    tb = min_feasible_tb(e0, 10.0, WU2018_YAW) * 1.01
    assert check_initial_error("yaw", e0, tb, 10.0, margin=1.0).feasible
    assert not check_initial_error("yaw", e0, tb, 10.0).feasible  # 80 % of it is not enough
    inf = check_initial_error("z", 3.0, 2.5, math.inf)
    assert inf.feasible and "unlimited" in inf.message and inf.max_reachable_e0 == math.inf
    hopeless = check_initial_error("yaw", 0.1, 5.0, 0.05, reference=PAPER_YAW_REFERENCE)
    assert not hopeless.feasible and hopeless.min_feasible_tb_s == math.inf
    assert hopeless.message.endswith("no t_b is feasible")


def test_check_rejects_bad_arguments():
    with pytest.raises(ValueError, match="axis must be one of"):
        check_initial_error("pitch", 0.1, 5.0, 10.0)
    with pytest.raises(ValueError, match="tau_limit must be > 0"):
        check_initial_error("yaw", 0.1, 5.0, 0.0)
    with pytest.raises(ValueError, match=r"margin must be in \(0, 1\]"):
        check_initial_error("yaw", 0.1, 5.0, 10.0, margin=1.5)
    with pytest.raises(ValueError, match="t_b_s must be a finite duration > 0"):
        peak_demand(0.1, 0.0, WU2018_YAW)
    with pytest.raises(ValueError, match="inertia must be finite and > 0"):
        AxisModel("x", inertia=0.0, linear_damping=0.0, quadratic_damping=0.0)
    with pytest.raises(ValueError, match="velocity bound must be a finite number >= 0"):
        ReferenceBound(velocity=-1.0)
