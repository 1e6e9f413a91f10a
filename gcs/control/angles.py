"""Angle helpers: wrapping, wrapped errors, and unwrapping for differentiators.

All angles in rad. ``wrap_pi`` maps to (-pi, pi] (ArduSub's ATTITUDE.yaw range).
"""

from __future__ import annotations

import math
from typing import overload

import numpy as np
from numpy.typing import ArrayLike

from .base import FloatArray

__all__ = ["wrap_pi", "angle_error", "Unwrapper"]

_TWO_PI = 2.0 * math.pi


@overload
def wrap_pi(a: float) -> float: ...
@overload
def wrap_pi(a: FloatArray) -> FloatArray: ...
@overload
def wrap_pi(a: ArrayLike) -> float | FloatArray: ...


def wrap_pi(a: ArrayLike) -> float | FloatArray:
    """Wrap angle(s) to (-pi, pi] (rad). Scalars give floats, arrays give arrays."""
    if isinstance(a, float | int):  # the loop's case (np.float64 is a float): no array round trip
        return _wrap_scalar(float(a))
    arr = np.asarray(a, dtype=float)
    if arr.ndim == 0:
        return _wrap_scalar(float(arr))
    wa = np.mod(arr + np.pi, _TWO_PI)  # in [0, 2 pi)
    wa = np.where(wa == 0.0, _TWO_PI, wa)  # -pi -> +pi
    return wa - np.pi


def _wrap_scalar(a: float) -> float:
    w = math.fmod(a + math.pi, _TWO_PI)
    if w <= 0.0:
        w += _TWO_PI  # fmod keeps the dividend's sign; -pi maps to +pi
    return w - math.pi


@overload
def angle_error(measured: float, desired: float) -> float: ...
@overload
def angle_error(measured: ArrayLike, desired: ArrayLike) -> float | FloatArray: ...


def angle_error(measured: ArrayLike, desired: ArrayLike) -> float | FloatArray:
    """Wrapped error ``wrap_pi(measured - desired)`` (rad), the sign of e = eta - eta_d.

    Example: measured 10 deg, desired 350 deg gives +20 deg (the vehicle is 20 deg
    clockwise of its target).
    """
    if isinstance(measured, float | int) and isinstance(desired, float | int):  # the loop's case
        return _wrap_scalar(float(measured) - float(desired))
    diff = np.asarray(np.subtract(measured, desired), dtype=float)
    return _wrap_scalar(float(diff)) if diff.ndim == 0 else wrap_pi(diff)


class Unwrapper:
    """Turn a wrapped angle stream into a continuous one (rad).

    Each new sample moves the output by the wrapped difference from the previous raw
    sample, so a yaw crossing 0/360 deg (or +-180 deg) gives a continuous signal and a
    differentiator fed with it sees no 2 pi jump. Works on scalars or arrays.
    """

    def __init__(self) -> None:
        self._raw: float | FloatArray | None = None
        self._out: float | FloatArray | None = None

    def reset(self) -> None:
        """Forget the history; the next sample is passed through unchanged."""
        self._raw = None
        self._out = None

    @overload
    def update(self, a: float) -> float: ...
    @overload
    def update(self, a: ArrayLike) -> float | FloatArray: ...

    def update(self, a: ArrayLike) -> float | FloatArray:
        """Continuous angle (rad) for raw angle sample ``a`` (rad, any range)."""
        raw: float | FloatArray
        if isinstance(a, float | int):  # the loop's case: no array round trip
            raw, prev, out = float(a), self._raw, self._out
            if isinstance(prev, float) and isinstance(out, float):  # angle_error's float case, inlined
                self._out = out = out + _wrap_scalar(raw - prev)
                self._raw = raw
                return out
            scalar = True
        else:
            arr = np.array(a, dtype=float)
            scalar = arr.ndim == 0
            raw = float(arr) if scalar else arr
        if self._raw is None or self._out is None:
            self._out = raw
        else:
            self._out = self._out + angle_error(raw, self._raw)
        self._raw = raw
        return self._out if scalar else np.array(self._out)
