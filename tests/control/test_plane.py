"""Plane paths: derivatives match numerical ones, headings follow the tangent."""

import math

import numpy as np
import pytest
from numpy.testing import assert_allclose

from gcs.control.plane import Circle, Lawnmower, PathHeading, PlaneAxis


def _numdiff(f, t, h=1e-4):
    return (f(t + h) - f(t - h)) / (2 * h)


@pytest.mark.parametrize("clockwise", [True, False])
def test_circle_derivatives_radius_and_tangent_heading(clockwise):
    c = Circle(1.0, -2.0, 1.5, 40.0, clockwise=clockwise, theta0_rad=0.3)
    for t in np.linspace(0, 40, 17):
        (x, vx, ax), (y, vy, ay) = c.sample_xy(t)
        assert math.hypot(x - 1.0, y + 2.0) == pytest.approx(1.5)
        assert math.hypot(vx, vy) == pytest.approx(2 * math.pi * 1.5 / 40.0)
        assert_allclose([vx, vy], [_numdiff(lambda s: c.sample_xy(s)[0][0], t),
                                   _numdiff(lambda s: c.sample_xy(s)[1][0], t)], atol=1e-7)
        assert_allclose([ax, ay], [_numdiff(lambda s: c.sample_xy(s)[0][1], t),
                                   _numdiff(lambda s: c.sample_xy(s)[1][1], t)], atol=1e-7)
        psi, r, _ = c.heading(t)
        # the heading points along the velocity
        assert math.cos(psi - math.atan2(vy, vx)) == pytest.approx(1.0)
        assert r == pytest.approx(_numdiff(lambda s: c.heading(s)[0], t), abs=1e-7)
    # clockwise seen from above in NED: from north (theta 0) towards east (+y)
    (_, vx, _), (_, vy, _) = Circle(0, 0, 1, 10, clockwise=clockwise).sample_xy(0)
    assert (vy > 0) == clockwise


def test_lawnmower_visits_its_corners_and_heading_is_continuous():
    lm = Lawnmower(0.0, 0.0, 10.0, 3.0, 3, speed_mps=0.2, turn_s=5.0)
    assert lm.points == ((0, 0), (10, 0), (10, 3), (0, 3), (0, 6), (10, 6))
    # 10 m legs and 3 m steps at 0.2 m/s, 4 turns of 5 s
    assert lm.t_end == pytest.approx(3 * 10 / 0.2 + 2 * 3 / 0.2 + 4 * 5.0)
    ts = np.linspace(0, lm.t_end, 4001)
    x = np.array([PlaneAxis(lm, 0).sample(t)[0] for t in ts])
    y = np.array([PlaneAxis(lm, 1).sample(t)[0] for t in ts])
    psi = np.array([PathHeading(lm).sample(t)[0] for t in ts])
    for px, py in lm.points:
        assert np.min(np.hypot(x - px, y - py)) < 1e-6
    # no jumps: the fastest turn (pi/2 in 5 s, min-jerk peak 1.875 x mean) moves 0.03 rad a sample
    assert np.max(np.abs(np.diff(psi))) < 0.05
    # along each leg the heading is the leg's direction
    k = np.searchsorted(ts, 25.0)
    assert psi[k] == pytest.approx(0.0) and x[k] == pytest.approx(5.0)
    for t in (25.0, 60.0, 120.0):
        for i in (0, 1):
            axis = PlaneAxis(lm, i)
            assert axis.sample(t)[1] == pytest.approx(_numdiff(lambda s, a=axis: a.sample(s)[0], t), abs=1e-6)
