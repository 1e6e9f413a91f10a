"""Performance metrics of a run (paper section 4, eq. 40, NOTES 7-8).

Inputs are sample arrays: times ``t`` (s) of shape (N,), errors of shape (N,) or (N, k)
(per column), thruster coefficients of shape (N, 6). Plain sample statistics (each sample
weighs the same, as in eq. 40), so use evenly spaced samples.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike

from .base import FloatArray

__all__ = [
    "DEPTH_BAND_M",
    "ANGLE_BAND_RAD",
    "rmse",
    "rmse_window_start",
    "u_rms",
    "u_rms_per_thruster",
    "max_abs_error_after",
    "convergence_time",
]

#: Default "on the trajectory" bands: 2 cm for positions, 2 deg for angles.
DEPTH_BAND_M = 0.02
ANGLE_BAND_RAD = math.radians(2.0)

_T_EPS_S = 1e-9

_FT_NAMES = {"smc_ft", "smc-ft", "smcft", "ft"}
_ASYM_NAMES = {"pid", "smc", "asmc", "smc_asym", "asymptotic"}


def _window(t: ArrayLike, err: ArrayLike, t_from: float) -> FloatArray:
    ta = np.asarray(t, dtype=float)
    ea = np.asarray(err, dtype=float)
    if ea.shape[0] != ta.shape[0]:
        raise ValueError(f"t and err lengths differ: {ta.shape[0]} vs {ea.shape[0]}")
    # 1 ns slack: sample times built by accumulating dt land a hair below t0 + tb
    return ea[ta >= t_from - _T_EPS_S]


def _scalar_or_columns(out: FloatArray) -> float | FloatArray:
    return float(out) if out.ndim == 0 else out


def rmse(t: ArrayLike, err: ArrayLike, t_from: float = -np.inf) -> float | FloatArray:
    """Root-mean-square of ``err`` over samples with ``t >= t_from`` (units of err).

    Returns a float for 1-D ``err``, an array per column for 2-D; NaN if no sample lies
    in the window (a run that ended before ``t_from``). Times within 1 ns below
    ``t_from`` count as inside (float time stamps)."""
    w = _window(t, err, t_from)
    if w.shape[0] == 0:
        return _scalar_or_columns(np.full(w.shape[1:], np.nan))
    return _scalar_or_columns(np.asarray(np.sqrt(np.mean(w * w, axis=0)), dtype=float))


def max_abs_error_after(t: ArrayLike, err: ArrayLike, t_from: float) -> float | FloatArray:
    """max |err| over samples with ``t >= t_from`` (float, or per column for 2-D); NaN if
    the window is empty."""
    w = _window(t, err, t_from)
    if w.shape[0] == 0:
        return _scalar_or_columns(np.full(w.shape[1:], np.nan))
    return _scalar_or_columns(np.asarray(np.max(np.abs(w), axis=0), dtype=float))


def rmse_window_start(t: ArrayLike, measured: ArrayLike, desired: ArrayLike, controller: str,
                      tb_s: float | None = None) -> float | None:
    """Start time (s) of the RMSE window per NOTES 7 (paper section 4).

    Parameters
    ----------
    t, measured, desired : array_like (N,)
        Times (s) and one axis's measured and desired values (wrap angle errors first:
        pass ``measured = error, desired = 0`` for yaw).
    controller : str
        "smc_ft" (also "smc-ft"): window starts at ``t[0] + tb_s``.
        "pid", "smc"/"asmc": at the first sample where measured - desired changes sign
        (or reaches 0) relative to the first sample: the first crossing.
    tb_s : float
        SMC-FT convergence time after the run start (s); required for "smc_ft".

    Returns
    -------
    float or None
        The window start, or None if the trajectory never crosses (PID/ASMC).
    """
    ta = np.asarray(t, dtype=float)
    name = controller.lower()
    if name in _FT_NAMES:
        if tb_s is None:
            raise ValueError("SMC-FT window needs tb_s")
        return float(ta[0] + tb_s)
    if name not in _ASYM_NAMES:
        raise ValueError(f"unknown controller {controller!r}; expected pid, smc/asmc or smc_ft")
    d = np.asarray(measured, dtype=float) - np.asarray(desired, dtype=float)
    s0 = np.sign(d[0])
    if s0 == 0:
        return float(ta[0])
    crossed = np.nonzero(np.sign(d) != s0)[0]
    return float(ta[crossed[0]]) if crossed.size else None


def u_rms(coeffs: ArrayLike) -> float:
    """Eq. 40 over all thrusters together: sqrt(mean of u^2 over samples and thrusters)
    (NOTES 8), coefficients in [-1, 1], shape (N, 6)."""
    c = np.asarray(coeffs, dtype=float)
    if c.ndim != 2:
        raise ValueError(f"coeffs must have shape (N, n_thrusters), got {c.shape}")
    return float(np.sqrt(np.mean(c * c)))


def u_rms_per_thruster(coeffs: ArrayLike) -> FloatArray:
    """Eq. 40 per thruster: sqrt(mean over samples of u_i^2), shape (n_thrusters,)."""
    c = np.asarray(coeffs, dtype=float)
    if c.ndim != 2:
        raise ValueError(f"coeffs must have shape (N, n_thrusters), got {c.shape}")
    return np.sqrt(np.mean(c * c, axis=0))


def convergence_time(t: ArrayLike, err: ArrayLike, band: float = DEPTH_BAND_M) -> float | None:
    """Earliest sample time after which |err| stays within ``band`` to the end (s).

    ``err`` is 1-D (one axis). Returns None if the last sample is outside the band.
    """
    ta = np.asarray(t, dtype=float)
    e = np.asarray(err, dtype=float)
    if e.ndim != 1 or e.shape != ta.shape:
        raise ValueError("t and err must be 1-D of the same length")
    outside = np.nonzero(np.abs(e) > band)[0]
    if outside.size == 0:
        return float(ta[0])
    k = outside[-1] + 1
    return float(ta[k]) if k < ta.size else None
