"""The authority a vehicle showed on one axis: its plant fitted from a flight's commands and rates.

Pure: arrays in, a fitted :class:`~gcs.control.feasibility.AxisModel` out. The model is the
one the feasibility check and the closed-loop prediction use, on one decoupled axis::

    tau(t - d) = M w_dot + D_l w + D_q |w| w + g        (the form of feasibility's AxisModel)

with ``tau`` the demand the app sent (N·m on yaw, N on z: the app's own units, so whatever
the vehicle's thrusters, ESCs and mixing make of a command is inside M, D and g: the
*authority* of a command), ``w`` the measured rate, ``d`` the dead time from command to
motion. A plant unlike the nominal one (ArduPilot SITL's own submarine has 4.6 times Wu
(2018)'s quadratic yaw drag, a quadratic thrust curve and a +-25 us ESC deadzone) shows up
as other numbers here, measured, not assumed.

The fit is the integral method of least squares: over windows of ``window_s`` the equation
integrates to::

    ∫ tau(t - d) dt = M (w(t1) - w(t0)) + D_l ∫ w dt + D_q ∫ |w| w dt + g (t1 - t0)

so no rate is differentiated (a gyro's noise would dominate w_dot). Windows do not overlap,
so the residuals are close to independent and the parameters' standard errors mean what
they say. The dead time is the one of a grid (``delays_s``) with the smallest residual.
The damping terms must be >= 0 and M > 0: a fit that breaks that is refitted without the
negative damping term (a two-term active set), and a fit with M <= 0 is no model at all.

Assumed: the vehicle level (heading rate = body yaw rate), the axis decoupled from the
others, the demand delivered without saturation (saturated steps are left out).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from .base import FloatArray
from .feasibility import AxisModel

__all__ = ["AxisFit", "NotExcited", "fit_axis", "MIN_PEAK_RATE", "MIN_R2", "DELAYS_S"]

#: the smallest peak |rate| that identifies the quadratic term (rad/s on yaw: ~6 deg/s; m/s on z)
MIN_PEAK_RATE = {"N·m": 0.1, "N": 0.05}
#: below this share of the integrated demand explained, the fit is no description of the axis
MIN_R2 = 0.8
#: dead times tried (s): 0 to 0.3 s in 10 ms (ArduSub's rc_loop, the link, the ESCs)
DELAYS_S = tuple(round(0.01 * k, 2) for k in range(31))


class NotExcited(ValueError):
    """The flight did not move the axis enough to fit it (the message says what was missing)."""


@dataclass(frozen=True, slots=True)
class AxisFit:
    """A fitted axis (SI). ``model``: M, D_l, D_q, g as an :class:`AxisModel`; ``stderr``:
    the standard error of each (same order and units; 0 for a term held at 0); ``delay_s``:
    the dead time; ``r2``: share of the integrated demand's variance the fit explains;
    ``windows``: how many windows it rests on; ``peak_rate``: the largest |rate| seen."""

    model: AxisModel
    stderr: tuple[float, float, float, float]
    delay_s: float
    r2: float
    windows: int
    peak_rate: float

    def describe(self) -> str:
        """One line for an operator: the numbers with their units and 95 % intervals."""
        m, u = self.model, self.model.unit
        mu = "kg m^2" if u == "N·m" else "kg"
        ru = "rad/s" if u == "N·m" else "m/s"
        se = self.stderr
        return (f"M {m.inertia:.3g} ±{1.96 * se[0]:.2g} {mu}, D_l {m.linear_damping:.3g} ±{1.96 * se[1]:.2g}, "
                f"D_q {m.quadratic_damping:.3g} ±{1.96 * se[2]:.2g} {u} per ({ru})^2, hold {m.hold:.2g} {u}, "
                f"dead time {self.delay_s * 1000:.0f} ms (R² {self.r2:.3f}, {self.windows} windows, "
                f"peak rate {self.peak_rate:.2g} {ru})")


def _cumtrapz(t: FloatArray, y: FloatArray) -> FloatArray:
    out = np.zeros_like(y)
    out[1:] = np.cumsum(0.5 * (y[1:] + y[:-1]) * np.diff(t))
    return out


def _solve(a: FloatArray, b: FloatArray) -> tuple[FloatArray, float, FloatArray]:
    """Least squares of ``a x = b`` with x[1], x[2] (the damping) >= 0 and x[0] (M) > 0 by a
    two-term active set: (x, residual sum of squares, standard errors); x NaN when none fits."""
    best: tuple[FloatArray, float, FloatArray] | None = None
    n = a.shape[0]
    for drop in ((), (1,), (2,), (1, 2)):
        keep = [j for j in range(4) if j not in drop]
        sub = a[:, keep]
        x_sub, *_ = np.linalg.lstsq(sub, b, rcond=None)
        x = np.zeros(4)
        x[keep] = x_sub
        if x[0] <= 0 or x[1] < 0 or x[2] < 0:
            continue
        rss = float(np.sum((sub @ x_sub - b) ** 2))
        if best is None or rss < best[1] - 1e-15:
            dof = max(n - len(keep), 1)
            cov = np.linalg.pinv(sub.T @ sub) * (rss / dof)
            se = np.zeros(4)
            se[keep] = np.sqrt(np.clip(np.diag(cov), 0.0, None))
            best = (x, rss, se)
        if not drop:  # the unconstrained fit is feasible: it is the answer
            break
    if best is None:
        return np.full(4, np.nan), math.inf, np.full(4, np.nan)
    return best


def fit_axis(t_s: ArrayLike, tau: ArrayLike, rate: ArrayLike, *, name: str, unit: str,
             valid: ArrayLike | None = None, window_s: float = 0.2,
             delays_s: tuple[float, ...] = DELAYS_S) -> AxisFit:
    """Fit ``tau(t - d) = M w_dot + D_l w + D_q |w| w + g`` on one axis (module notes).

    Parameters
    ----------
    t_s : array_like (N,)
        Step times (s), increasing.
    tau : array_like (N,)
        The demand sent on the axis at each step (N·m yaw, N z), held until the next step.
    rate : array_like (N,)
        The measured rate at each step (rad/s, m/s).
    name, unit : str
        The axis' operator name ("heading", "depth") and tau's unit ("N·m", "N").
    valid : array_like of bool (N,), optional
        Steps to use (running, not saturated, not neutral); a window with any invalid step
        in it, or in the longest dead time before it, is left out. Default: all.
    window_s : float
        Integration window (s), > 0: a few loop periods and well under the axis' time constant.
    delays_s : tuple of float
        Dead times to try (s), each >= 0.

    Raises
    ------
    NotExcited
        Too few valid windows, a peak |rate| under :data:`MIN_PEAK_RATE`, or no fit with
        M > 0 explaining :data:`MIN_R2` of the demand.
    """
    t = np.asarray(t_s, dtype=float)
    u = np.asarray(tau, dtype=float)
    w = np.asarray(rate, dtype=float)
    ok = np.ones(t.shape, bool) if valid is None else np.asarray(valid, dtype=bool)
    if not (t.shape == u.shape == w.shape == ok.shape and t.ndim == 1):
        raise ValueError(f"t_s, tau, rate and valid must be 1-D of one length, got {t.shape}, {u.shape}, "
                         f"{w.shape}, {ok.shape}")
    if not (window_s > 0 and math.isfinite(window_s)) or any(not (d >= 0) for d in delays_s) or not delays_s:
        raise ValueError(f"window_s must be > 0 and delays_s >= 0, got {window_s}, {delays_s}")
    ok = ok & np.isfinite(t) & np.isfinite(u) & np.isfinite(w)
    if t.size and np.any(np.diff(t) <= 0):
        raise ValueError("t_s must be increasing")
    peak = float(np.max(np.abs(w[ok]))) if ok.any() else 0.0
    need = MIN_PEAK_RATE.get(unit, 0.0)
    if peak < need:
        raise NotExcited(f"cannot fit the {name}: peak rate {peak:.3g} under {need:g} (no turn large enough seen)")
    # windows of whole steps, each starting and ending on a step; all its steps valid
    edges = [0]
    for i in range(1, t.size):
        if t[i] - t[edges[-1]] >= window_s:
            edges.append(i)
    starts, ends = np.array(edges[:-1], dtype=int), np.array(edges[1:], dtype=int)
    bad = np.concatenate([[0], np.cumsum(~ok)])
    # the delayed demand reaches back up to max(delays_s) before a window: those steps too
    back = np.clip(np.searchsorted(t, t[starts] - max(delays_s), side="right") - 2, 0, None)
    whole = (bad[ends + 1] - bad[back]) == 0
    starts, ends = starts[whole], ends[whole]
    if starts.size < 12:
        raise NotExcited(f"cannot fit the {name}: {starts.size} clean {window_s:g}-s windows (12 needed)")
    wi = _cumtrapz(t, w)
    qi = _cumtrapz(t, np.abs(w) * w)
    dt_win = t[ends] - t[starts]
    a = np.column_stack([w[ends] - w[starts], wi[ends] - wi[starts], qi[ends] - qi[starts], dt_win])
    # the demand is held between steps (zero-order hold): its exact integral, shifted by d
    held = np.concatenate([[0.0], np.cumsum(u[:-1] * np.diff(t))])

    def held_at(x: FloatArray) -> FloatArray:
        j = np.clip(np.searchsorted(t, x, side="right") - 1, 0, t.size - 1)
        return held[j] + u[j] * (x - t[j])

    best: tuple[float, float, FloatArray, FloatArray, FloatArray] | None = None
    for d in delays_s:
        b = held_at(t[ends] - d) - held_at(t[starts] - d)
        x, rss, se = _solve(a, b)
        if np.isfinite(x).all() and (best is None or rss < best[1]):
            best = (d, rss, x, se, b)
    if best is None:
        raise NotExcited(f"cannot fit the {name}: no fit with a positive inertia")
    d, rss, x, se, b = best
    tss = float(np.sum((b - b.mean()) ** 2))
    r2 = 1.0 - rss / tss if tss > 0 else 0.0
    if r2 < MIN_R2:
        raise NotExcited(f"cannot fit the {name}: the model explains {r2:.0%} of the demand ({MIN_R2:.0%} needed)")
    model = AxisModel(name, inertia=float(x[0]), linear_damping=float(x[1]), quadratic_damping=float(x[2]),
                      hold=float(x[3]), unit=unit)
    return AxisFit(model, (float(se[0]), float(se[1]), float(se[2]), float(se[3])), float(d), float(r2),
                   int(starts.size), peak)

