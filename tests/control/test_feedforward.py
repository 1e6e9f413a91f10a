"""A new set point's move fed forward (gcs.control.feedforward, gcs.runtime.control_stage): the demand of
the sliding surface's motion against its closed form, the nominal plant driven by it alone following the
surface, and the stage adding it within tau_limit only while a target's move lasts."""

from __future__ import annotations

import math
from types import SimpleNamespace

import numpy as np
import pytest
from numpy.testing import assert_allclose

from gcs.control import YAW, Z
from gcs.control.feasibility import WU2018_HEAVE, WU2018_YAW
from gcs.control.feedforward import SurfaceMove
from gcs.runtime.control_stage import ControllerStage
from gcs.runtime.stages import Tracking
from gcs.runtime.targets import Restart


def _quintic(s: float, T: float) -> tuple[float, float, float]:
    """xi, xi_dot, xi_ddot of the TBG (paper eq. 27-28), written out."""
    return (10 * s**3 - 15 * s**4 + 6 * s**5, (30 * s**2 - 60 * s**3 + 30 * s**4) / T,
            (60 * s - 180 * s**2 + 120 * s**3) / T**2)


def test_the_demand_is_the_plants_force_along_the_surface():
    """alpha0 = 1: e = e0 (1 - xi + delta)/(1 + delta), so w = -e0 xi_dot/(1 + delta), w_dot = -e0 xi_ddot/(1 + delta),
    and the demand is M w_dot + D_l w + D_q |w| w."""
    e0, t0, tb, delta = -0.3, 4.0, 2.0, 0.001
    move = SurfaceMove(t0, tb, e0, 1.0, delta)
    m = WU2018_HEAVE
    for t in np.linspace(t0, t0 + tb, 41):
        _, xd, xdd = _quintic((t - t0) / tb, tb)
        w, w_dot = -e0 * xd / (1 + delta), -e0 * xdd / (1 + delta)
        assert_allclose(move.rates(t), (w, w_dot), rtol=1e-9, atol=1e-12)
        assert_allclose(move.demand(t, m), m.inertia * w_dot + m.linear_damping * w + m.quadratic_damping * abs(w) * w,
                        rtol=1e-9, atol=1e-12)
    assert move.demand(t0 - 0.01, m) == 0.0 and move.demand(t0 + tb + 0.01, m) == 0.0
    # a dive (e0 < 0: above the target) pushes down first (+z), then brakes
    assert move.demand(t0 + 0.2 * tb, m) > 0.0 > move.demand(t0 + 0.8 * tb, m)


@pytest.mark.parametrize("model, e0", [(WU2018_HEAVE, -0.3), (WU2018_YAW, math.radians(90.0))])
def test_the_nominal_plant_driven_by_the_demand_alone_follows_the_surface(model, e0):
    """Integrate M w_dot + D_l w + D_q |w| w = demand(t) (RK4, 1 ms) from rest: the axis follows target + e(t)
    of the surface and arrives at t_b with the surface's residual, no controller involved."""
    t0, tb, a0, delta = 1.0, 2.0, 1.005, 0.001
    move = SurfaceMove(t0, tb, e0, a0, delta)

    def accel(t: float, w: float) -> float:
        return (move.demand(t, model) - model.linear_damping * w - model.quadratic_damping * abs(w) * w) / model.inertia

    dt, t, x, w = 1e-3, t0, e0, 0.0  # x: the error, the set point at 0
    worst = 0.0
    while t < t0 + tb - 1e-9:
        k1x, k1w = w, accel(t, w)
        k2x, k2w = w + 0.5 * dt * k1w, accel(t + 0.5 * dt, w + 0.5 * dt * k1w)
        k3x, k3w = w + 0.5 * dt * k2w, accel(t + 0.5 * dt, w + 0.5 * dt * k2w)
        k4x, k4w = w + dt * k3w, accel(t + dt, w + dt * k3w)
        x += dt / 6 * (k1x + 2 * k2x + 2 * k3x + k4x)
        w += dt / 6 * (k1w + 2 * k2w + 2 * k3w + k4w)
        t += dt
        e_surface = e0 * ((1 - _quintic(min((t - t0) / tb, 1.0), tb)[0] + delta) / (1 + delta)) ** a0
        worst = max(worst, abs(x - e_surface))
    assert worst < 1e-4 * abs(e0)
    assert abs(x) < 2e-3 * abs(e0) and abs(w) < 1e-3 * abs(e0)


class _Law:
    """A control law that always asks for ``out`` (N, N·m) on every axis."""

    def __init__(self, out: float) -> None:
        self.out, self.starts = out, 0

    def start(self, t, e, e_dot, tb_s, tau0=None):
        self.starts += 1

    def update(self, t, e, e_dot, saturated=False):
        return [self.out] * 6

    def output(self):
        return SimpleNamespace(tau_eta=np.full(6, self.out))


def _trk(ez: float = -0.3, eyaw: float = 0.0) -> Tracking:
    return Tracking([0.0] * 6, [0.0] * 6, [0, 0, ez, 0, 0, eyaw], [0.0] * 6)


def test_the_stage_adds_a_targets_move_within_tau_limit_until_t_b():
    limits = [math.inf, math.inf, 20.0, math.inf, math.inf, 10.0]
    stage = ControllerStage(_Law(1.0), 2.0, {Z: WU2018_HEAVE, YAW: WU2018_YAW}, limits)
    stage.start(0.0, _trk())
    assert stage.update(0.5, _trk(), False) == [1.0] * 6  # no target yet: the law alone
    note = stage.restart(10.0, _trk(), Restart(2.0, ((Z, 0.8),)))
    assert note.endswith("with t_b = 2 s (its move fed forward)")
    move = SurfaceMove(10.0, 2.0, -0.3, 1.005, 0.001)
    tau = stage.update(10.4, _trk(), False)
    assert_allclose(tau[Z], 1.0 + move.demand(10.4, WU2018_HEAVE), rtol=1e-12)
    assert tau[YAW] == 1.0  # only the target's axis
    big = ControllerStage(_Law(15.0), 2.0, {Z: WU2018_HEAVE}, limits)
    big.restart(10.0, _trk(), Restart(2.0, ((Z, 0.8),)))
    peak = max(big.update(t, _trk(), False)[Z] for t in np.linspace(10.0, 12.0, 201))
    assert peak == 20.0  # the law's 15 N plus the move's ~11 N: held at tau_limit
    assert stage.update(12.5, _trk(), False)[Z] == 1.0  # after t_b: the law alone


def test_a_recapture_a_restart_without_targets_or_a_stage_without_models_feeds_nothing():
    models = {Z: WU2018_HEAVE, YAW: WU2018_YAW}
    stage = ControllerStage(_Law(0.0), 2.0, models)
    stage.restart(10.0, _trk(eyaw=1.0), Restart(2.0, ((Z, 0.8), (YAW, 0.0))))
    assert stage.update(10.5, _trk(), False)[YAW] != 0.0
    stage.recapture(10.6, _trk(), YAW, 0.0)  # the pilot moved the heading: its move is not the surface's
    tau = stage.update(10.7, _trk(), False)
    assert tau[YAW] == 0.0 and tau[Z] != 0.0
    stage.restart(11.0, _trk(), Restart(None))  # restart convergence: the trajectory's, not a move to a set point
    assert stage.update(11.5, _trk(), False) == [0.0] * 6
    bare = ControllerStage(_Law(0.0), 2.0)  # PID, ASMC or target_feedforward: false
    bare.restart(10.0, _trk(), Restart(2.0, ((Z, 0.8),)))
    assert bare.update(10.5, _trk(), False) == [0.0] * 6 and "fed forward" not in bare.restart(
        10.0, _trk(), Restart(2.0, ((Z, 0.8),)))


def test_the_feed_forward_leaves_the_laws_own_output_alone():
    """The law's list is its output (and what a restart starts bumpless from): the stage adds the move to a
    copy, so the law's output stays the law's while the demand carries the move."""
    own = [1.0] * 6

    class Law(_Law):
        def update(self, t, e, e_dot, saturated=False):
            return own

        def output(self):
            return SimpleNamespace(tau_eta=np.array(own))

    stage = ControllerStage(Law(1.0), 2.0, {Z: WU2018_HEAVE})
    stage.restart(10.0, _trk(), Restart(2.0, ((Z, 0.8),)))
    tau = stage.update(10.4, _trk(), False)
    assert tau[Z] != 1.0 and own == [1.0] * 6 and stage.output().tau_eta[Z] == 1.0
