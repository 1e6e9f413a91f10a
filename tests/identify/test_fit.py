"""gcs identify's fit against closed forms (issue 24): an axis simulated from known numbers is
recovered, the thrust scale and the added mass stay one ratio, and a flight that did not move
an axis says so instead of giving a number."""

from __future__ import annotations

import math

import numpy as np
import pytest

from gcs.control.authority import NotExcited
from gcs.identify.data import FlightData
from gcs.identify.fit import identify, predict_axis
from gcs.identify.manoeuvre import SURFACE_CLEARANCE_M, manoeuvre_legs

M_Z, DL_Z, DQ_Z, G_Z = 30.0, 5.0, 40.0, 2.0  # heave per thrust: kg, N s/m, N s^2/m^2, N
M_N, DL_N, DQ_N = 0.3, 0.08, 1.5  # yaw per thrust: kg m^2, N m s/rad, N m s^2/rad^2
DT = 0.02


def _axis(t, force, m, dl, dq, g):
    """Exact-enough rates of ``m v' + dl v + dq |v| v + g = force`` (RK4 at 1 ms, then sampled)."""
    fine = np.arange(0.0, t[-1] + DT, 0.001)
    f = np.interp(fine, t, force)
    v = np.zeros_like(fine)
    acc = lambda vv, ff: (ff - g - dl * vv - dq * abs(vv) * vv) / m  # noqa: E731
    for k in range(1, fine.size):
        h, x, ff = 0.001, v[k - 1], f[k - 1]
        k1 = acc(x, ff); k2 = acc(x + h * k1 / 2, ff); k3 = acc(x + h * k2 / 2, ff); k4 = acc(x + h * k3, ff)  # noqa: E702
        v[k] = x + h * (k1 + 2 * k2 + 2 * k3 + k4) / 6
    return np.interp(t, fine, v)


def flight(excite_heave=True, excite_yaw=True, seconds=80.0) -> FlightData:
    """A synthetic flight: square-ish force steps of several sizes on both axes (held, as a
    zero-order hold at 50 Hz), depth and heading integrated from the rates."""
    t = np.arange(0.0, seconds, DT)
    rng = np.random.default_rng(3)
    levels = rng.uniform(-1, 1, int(seconds / 2.5) + 1)
    step = levels[(t // 2.5).astype(int)]
    fz = G_Z + (25.0 * step if excite_heave else 0.0)
    fn = 0.6 * np.roll(step, 40) if excite_yaw else np.zeros_like(t)
    w = _axis(t, fz, M_Z, DL_Z, DQ_Z, G_Z)
    r = _axis(t, fn, M_N, DL_N, DQ_N, 0.0)
    depth = 20.0 + np.concatenate([[0.0], np.cumsum(0.5 * (w[1:] + w[:-1]) * DT)])
    yaw = np.concatenate([[0.0], np.cumsum(0.5 * (r[1:] + r[:-1]) * DT)])
    wrench = np.zeros((t.size, 6))
    wrench[:, 2], wrench[:, 5] = fz, fn
    return FlightData(t, depth, w, yaw, r, wrench, np.full(t.size, 14.8), np.ones(t.size, bool), "synthetic",
                      "exact")


def test_the_fit_recovers_both_axes_of_a_closed_form_flight():
    res = identify(flight(), mass_kg=11.5, thrust_scale=1.0)
    h, y = res.axes["heave"].fit, res.axes["yaw"].fit
    assert h is not None and y is not None
    for got, want in ((h.model.inertia, M_Z), (h.model.linear_damping, DL_Z), (h.model.quadratic_damping, DQ_Z),
                      (y.model.inertia, M_N), (y.model.quadratic_damping, DQ_N)):
        assert got == pytest.approx(want, rel=0.03)
    assert h.model.hold == pytest.approx(G_Z, abs=0.05)
    assert res.param("Z_wdot").value == pytest.approx(-(M_Z - 11.5), rel=0.05)
    assert res.param("net buoyancy").value == pytest.approx(G_Z, abs=0.05)
    assert res.axes["heave"].r2_heldout > 0.99 and res.axes["yaw"].r2_heldout > 0.99


def test_the_thrust_scale_and_the_added_mass_stay_one_ratio():
    """The per-thrust numbers do not move with the thrust scale; the physical ones scale, and
    the report says which rests on an assumption."""
    d = flight()
    one, two = identify(d, 11.5), identify(d, 11.5, thrust_scale=2.0)
    assert one.axes["heave"].fit.model.inertia == two.axes["heave"].fit.model.inertia
    assert two.param("Z_wdot").value == pytest.approx(-(2 * one.axes["heave"].fit.model.inertia - 11.5))
    assert two.param("net buoyancy").value == pytest.approx(2 * one.param("net buoyancy").value)
    assert "assumed" in one.param("Z_w").note and two.param("Z_w").note == ""
    assert "I_z" in one.param("N_rdot").note  # not weighed: only I_z + |N_rdot| is measured


def test_an_axis_that_did_not_move_is_not_identified():
    res = identify(flight(excite_yaw=False), 11.5)
    assert res.axes["yaw"].fit is None
    assert res.axes["yaw"].problem.startswith("cannot identify yaw: not excited")
    assert res.param("N_rdot") is None and res.axes["heave"].fit is not None
    with pytest.raises(NotExcited, match="nothing to identify"):
        d = flight()
        identify(FlightData(d.t_s, d.depth_m * 0 + 0.1, d.heave_rate_mps, d.yaw_rad, d.yaw_rate_rps, d.wrench,
                            d.volts, d.valid, "surface", "exact"), 11.5)


def test_a_total_inertia_under_the_dry_mass_bounds_the_thrust_scale():
    """Added mass is >= 0: a heave inertia per thrust (30 kg) under the weighed mass (45 kg) means
    the thrusters give at least 1.5 x the curve; unknown, the scale is taken at that bound; given
    below it, the impossible added mass is said."""
    free = identify(flight(), mass_kg=45.0)
    m_per = free.axes["heave"].fit.model.inertia
    assert free.thrust_scale == pytest.approx(45.0 / m_per) and free.param("Z_wdot").value == pytest.approx(0.0)
    assert "the least the dry mass allows" in free.param("Z_w").note
    forced = identify(flight(), mass_kg=45.0, thrust_scale=1.0)
    z = forced.param("Z_wdot")
    assert z.value > 0 and "impossible" in z.note


def test_the_prediction_is_the_equation_of_motion():
    t = np.arange(0.0, 10.0, DT)
    force = np.full(t.size, 10.0)
    res = identify(flight(), 11.5)
    v = predict_axis(res.axes["heave"].fit, t, force, 0.0)
    m = res.axes["heave"].fit.model
    # terminal rate where the damping balances the force
    disc = m.linear_damping ** 2 + 4 * m.quadratic_damping * (10.0 - m.hold)
    assert v[-1] == pytest.approx((-m.linear_damping + math.sqrt(disc)) / (2 * m.quadratic_damping), rel=1e-3)


def test_the_manoeuvre_stays_in_its_envelope_and_under_the_surface():
    for start, lo, hi in ((0.2, -0.2, 0.95), (3.0, 0.5, 4.0), (0.0, -0.2, 10.0)):
        man = manoeuvre_legs(start, 100.0, lo, hi)
        depths = [leg["depth"] for leg in man.legs]
        assert min(depths) >= max(lo, SURFACE_CLEARANCE_M) and max(depths) <= hi
        assert all(b["at_s"] > a["at_s"] for a, b in zip(man.legs, man.legs[1:], strict=False))
    with pytest.raises(ValueError, match="smaller scale"):
        manoeuvre_legs(0.2, 0.0, -0.2, 0.6)
    assert len(manoeuvre_legs(0.2, 0.0, -0.2, 0.6, scale=0.4).legs) == 16
