"""The closed-loop prediction (gcs.control.predict): its plant step against closed forms, and
what it says of the shipped profile on the nominal plant and on a high-drag one."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from gcs.control.feasibility import WU2018_YAW, AxisModel
from gcs.control.predict import BAND_FROM, _step_rate, predict_tb, smallest_holding_tb
from gcs.profile import load_profile
from gcs.runtime.build import build_controller, build_reference

ROOT = Path(__file__).resolve().parents[2]
PROFILE = load_profile(ROOT / "profiles/tuned-smcft-50hz.yaml")
#: ArduPilot SITL's submarine as the app's demand sees it (fitted from a firmware run: 3.4x Wu's D_q)
DRAGGY = AxisModel("heading", inertia=0.06, linear_damping=0.0, quadratic_damping=5.2, unit="N·m")


def _run(model: AxisModel, steps: int, dt: float, tau: float, w: float = 0.0) -> float:
    for _ in range(steps):
        w = _step_rate(w, tau, model, dt)
    return w


def test_the_plant_step_follows_the_linear_closed_form():
    lin = AxisModel("heading", inertia=0.3, linear_damping=0.5, quadratic_damping=0.0, unit="N·m")
    tau, dt = 0.4, 1e-4
    for t in (0.2, 0.6, 2.0):
        exact = tau / 0.5 * (1.0 - math.exp(-0.5 * t / 0.3))
        assert _run(lin, round(t / dt), dt, tau) == pytest.approx(exact, rel=2e-3)


def test_the_plant_step_settles_at_the_quadratic_terminal_rate_and_is_stable_when_stiff():
    tau = 1.3
    for dt in (1e-3, 0.5):  # 0.5 s is far beyond M / (2 D_q w): the implicit step stays put
        w = _run(DRAGGY, 400, dt, tau)
        assert w == pytest.approx(math.sqrt(tau / 5.2), rel=1e-6)
        assert _run(DRAGGY, 400, dt, -tau) == pytest.approx(-w, rel=1e-6)


def _predict(model: AxisModel, e0_deg: float, tb: float, delay_s: float = 0.04):
    eta = np.zeros(6)
    eta[5] = math.radians(270.0 + e0_deg)
    ref = build_reference(PROFILE, eta)[5]
    return predict_tb(build_controller(PROFILE.controller, tb), model, math.radians(e0_deg), tb,
                      rate_hz=PROFILE.loop.rate_hz, delay_s=delay_s, reference=ref)


def test_the_shipped_profile_holds_on_the_nominal_plant_from_a_large_turn():
    p = _predict(WU2018_YAW, -96.0, 5.0)
    assert p.holds and math.degrees(p.max_after) < 0.5 and p.in_band_from_s <= BAND_FROM * 5.0
    assert abs(math.degrees(p.e[0]) + 96.0) < 1e-9  # it starts where it was asked to


def test_on_the_high_drag_plant_t_b_5_does_not_hold_and_the_smallest_t_b_offered_does():
    p = _predict(DRAGGY, -96.0, 5.0)
    assert not p.holds and math.degrees(p.max_after) > 5.0  # the firmware flew 12.9 deg after t_b
    best = smallest_holding_tb(lambda tb: _predict(DRAGGY, -96.0, tb), 5.0)
    assert 5.0 < best < 15.0 and best % 0.5 == 0.0
    assert _predict(DRAGGY, -96.0, best).holds
    assert not _predict(DRAGGY, -96.0, best - 0.5).holds  # the smallest, to its resolution


def test_a_small_turn_holds_even_on_the_high_drag_plant():
    assert _predict(DRAGGY, -10.0, 5.0).holds


def test_none_holds_when_no_t_b_up_to_the_limit_does():
    sluggish = AxisModel("heading", inertia=5.0, linear_damping=0.0, quadratic_damping=400.0, unit="N·m")
    assert smallest_holding_tb(lambda tb: _predict(sluggish, -96.0, tb), 5.0, limit_s=8.0) == math.inf
