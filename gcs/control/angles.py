"""Angle helpers: wrapping, wrapped errors, and unwrapping for differentiators.

All angles in rad. ``wrap_pi`` maps to (-pi, pi] (ArduSub's ATTITUDE.yaw range).
"""

from __future__ import annotations

import math

import numpy as np

__all__ = ["wrap_pi", "angle_error", "Unwrapper"]

_TWO_PI = 2.0 * math.pi


def wrap_pi(a):
    """Wrap angle(s) to (-pi, pi] (rad). Scalars give floats, arrays give arrays."""
    if np.ndim(a) == 0:
        a = float(a)
        w = math.fmod(a + math.pi, _TWO_PI)
        if w <= 0.0:
            w += _TWO_PI  # fmod keeps the dividend's sign; -pi maps to +pi
        return w - math.pi
    arr = np.asarray(a, dtype=float)
    w = np.mod(arr + np.pi, _TWO_PI)  # in [0, 2 pi)
    w = np.where(w == 0.0, _TWO_PI, w)  # -pi -> +pi
    return w - np.pi


def angle_error(measured, desired):
    """Wrapped error ``wrap_pi(measured - desired)`` (rad), the sign of e = eta - eta_d.

    Example: measured 10 deg, desired 350 deg gives +20 deg (the vehicle is 20 deg
    clockwise of its target).
    """
    return wrap_pi(np.subtract(measured, desired))


class Unwrapper:
    """Turn a wrapped angle stream into a continuous one (rad).

    Each new sample moves the output by the wrapped difference from the previous raw
    sample, so a yaw crossing 0/360 deg (or +-180 deg) gives a continuous signal and a
    differentiator fed with it sees no 2 pi jump. Works on scalars or arrays.
    """

    def __init__(self) -> None:
        self._raw = None
        self._out = None

    def reset(self) -> None:
        """Forget the history; the next sample is passed through unchanged."""
        self._raw = None
        self._out = None

    def update(self, a):
        """Continuous angle (rad) for raw angle sample ``a`` (rad, any range)."""
        scalar = np.ndim(a) == 0
        raw = float(a) if scalar else np.array(a, dtype=float)
        if self._raw is None:
            self._out = raw
        else:
            self._out = self._out + wrap_pi(np.subtract(raw, self._raw))
        self._raw = raw
        return self._out if scalar else np.array(self._out)
