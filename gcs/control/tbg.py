"""Time-base generator (TBG) and the predefined-time gain alpha(t).

Paper eq. 27-29 with the errata of NOTES 1-2: the quintic gives xi(t0) = 0, xi(tb) = 1,
xi_dot = xi_ddot = 0 at both ends, and the gain uses the *derivative*,

    alpha(t) = alpha0 * xi_dot(t) / ((1 - xi(t)) + delta),   t0 <= t <= tb,
    alpha(t) = alpha_c,                                       t > tb.

On the sliding surface ``e_dot = -alpha(t) e`` this has the exact solution
``e(t) = e(t0) * ((1 - xi(t) + delta) / (1 + delta)) ** alpha0``, so the error ratio at
``tb`` is :func:`predicted_error_ratio` whatever the initial error.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from .base import FloatArray, axis_array

__all__ = ["TimeBaseGenerator", "TBGGain", "predicted_error_ratio"]


@dataclass(frozen=True, slots=True)
class TimeBaseGenerator:
    """Quintic 0 -> 1 transition between ``t0`` and ``tb`` (paper eq. 27-28).

    Parameters
    ----------
    t0 : float
        Start time (s).
    tb : float
        ABSOLUTE time (s) at which xi reaches 1; must be > t0.

    Notes
    -----
    Clamped outside [t0, tb]: xi = 0 before t0 and 1 after tb, derivatives 0 outside.
    """

    t0: float
    tb: float

    def __post_init__(self) -> None:
        if not (np.isfinite(self.t0) and np.isfinite(self.tb)):
            raise ValueError(f"t0 and tb must be finite, got t0={self.t0}, tb={self.tb}")
        if not self.tb > self.t0:
            raise ValueError(f"tb must be > t0 (tb is absolute), got t0={self.t0}, tb={self.tb}")

    @property
    def duration_s(self) -> float:
        """tb - t0 (s)."""
        return self.tb - self.t0

    def _s(self, t: float) -> float:
        return (t - self.t0) / (self.tb - self.t0)

    def xi(self, t: float) -> float:
        """xi(t) = 10 s^3 - 15 s^4 + 6 s^5, s = (t - t0)/(tb - t0) (eq. 27), clamped to [0, 1]."""
        s = self._s(t)
        if s <= 0.0:
            return 0.0
        if s >= 1.0:
            return 1.0
        return s * s * s * (10.0 + s * (-15.0 + 6.0 * s))

    def xi_dot(self, t: float) -> float:
        """d xi/dt (1/s) = 30 s^2 (1 - s)^2 / (tb - t0) (eq. 28); 0 outside [t0, tb]."""
        s = self._s(t)
        if s <= 0.0 or s >= 1.0:
            return 0.0
        u = s * (1.0 - s)
        return 30.0 * u * u / (self.tb - self.t0)

    def xi_ddot(self, t: float) -> float:
        """d^2 xi/dt^2 (1/s^2) = 60 s (1 - s)(1 - 2 s) / (tb - t0)^2; 0 outside [t0, tb]."""
        s = self._s(t)
        if s <= 0.0 or s >= 1.0:
            return 0.0
        T = self.tb - self.t0
        return 60.0 * s * (1.0 - s) * (1.0 - 2.0 * s) / (T * T)


def predicted_error_ratio(alpha0: ArrayLike, delta: ArrayLike) -> float | FloatArray:
    """Closed-form e(tb)/e(t0) on the sliding surface: (delta / (1 + delta)) ** alpha0.

    About 1.0e-3 for the paper's alpha0 = 1.005, delta = 0.001 (NOTES 1).
    """
    a0 = np.asarray(alpha0, dtype=float)
    d = np.asarray(delta, dtype=float)
    out = (d / (1.0 + d)) ** a0
    return float(out) if out.ndim == 0 else out


class TBGGain:
    """Predefined-time sliding gain alpha(t) (paper eq. 29, NOTES 1), per axis.

    Parameters
    ----------
    alpha0 : float or array_like (6,)
        alpha0 = 1 + epsilon, 0 < epsilon << 1 (dimensionless). Paper: 1.005.
    delta : float or array_like (6,)
        0 < delta << 1 (dimensionless); sets the residual ratio at tb. Paper: 0.001.
    alpha_c : float or array_like (6,)
        Constant gain after tb (1/s). Paper: 10 (depth), 5 (heading).

    The three are stored as read-only (6,) arrays (attributes of the same names).
    """

    __slots__ = ("_alpha0", "_delta", "_alpha_c")

    def __init__(self, alpha0: ArrayLike = 1.005, delta: ArrayLike = 0.001, alpha_c: ArrayLike = 10.0) -> None:
        self._alpha0 = axis_array(alpha0, "alpha0", nonneg=True)
        self._delta = axis_array(delta, "delta")
        self._alpha_c = axis_array(alpha_c, "alpha_c", nonneg=True)
        if (self._delta <= 0).any():
            raise ValueError(f"delta must be > 0, got {self._delta}")

    @property
    def alpha0(self) -> FloatArray:
        return self._alpha0

    @property
    def delta(self) -> FloatArray:
        return self._delta

    @property
    def alpha_c(self) -> FloatArray:
        return self._alpha_c

    def __repr__(self) -> str:
        return (f"TBGGain(alpha0={self._alpha0.tolist()}, delta={self._delta.tolist()}, "
                f"alpha_c={self._alpha_c.tolist()})")

    def alpha(self, tbg: TimeBaseGenerator, t: float) -> FloatArray:
        """alpha(t) (1/s), shape (6,): alpha0 xi_dot / ((1 - xi) + delta) on [t0, tb],
        alpha_c after tb, 0 before t0 (xi_dot = 0 there)."""
        if t > tbg.tb:
            return self.alpha_c.copy()
        return self.alpha0 * (tbg.xi_dot(t) / ((1.0 - tbg.xi(t)) + self.delta))
