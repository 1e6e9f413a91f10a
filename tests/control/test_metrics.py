"""Metrics (paper section 4, eq. 40, NOTES 7-8) against hand-computed values."""

import math

import numpy as np
import pytest
from numpy.testing import assert_allclose

from gcs.control import (
    ANGLE_BAND_RAD,
    DEPTH_BAND_M,
    convergence_time,
    max_abs_error_after,
    rmse,
    rmse_window_start,
    u_rms,
    u_rms_per_thruster,
)

T = np.arange(0.0, 1.0, 0.1)  # 0.0 .. 0.9
ERR = np.array([3.0, -4.0, 0.0, 1.0, -1.0, 0.0, 2.0, 0.0, 0.0, 0.0])


def test_rmse_by_hand():
    assert_allclose(rmse(T, ERR), math.sqrt((9 + 16 + 1 + 1 + 4) / 10))
    assert_allclose(rmse(T, ERR, t_from=0.3), math.sqrt((1 + 1 + 4) / 7))
    assert_allclose(rmse(T, np.column_stack([ERR, 2 * ERR]), 0.3),
                    [math.sqrt(6 / 7), 2 * math.sqrt(6 / 7)])
    assert math.isnan(rmse(T, ERR, t_from=5.0))  # run ended before the window
    assert_allclose(rmse(T, ERR, t_from=0.3 + 5e-10), math.sqrt(6 / 7))  # float time stamps
    assert np.isnan(rmse(T, np.column_stack([ERR, ERR]), 9.0)).all()


def test_max_abs_error_after():
    assert max_abs_error_after(T, ERR, 0.0) == 4.0
    assert max_abs_error_after(T, ERR, 0.25) == 2.0
    assert math.isnan(max_abs_error_after(T, ERR, 2.0))


def test_window_start_notes7():
    t = np.arange(0, 10, 1.0)
    desired = np.full(10, 0.5)
    measured = np.array([0.0, 0.2, 0.4, 0.49, 0.55, 0.5, 0.45, 0.5, 0.5, 0.5])
    assert rmse_window_start(t, measured, desired, "pid") == 4.0  # first crossing
    assert rmse_window_start(t, measured, desired, "asmc") == 4.0
    assert rmse_window_start(t, measured, desired, "SMC_FT", tb_s=5.0) == 5.0
    assert rmse_window_start(t, np.zeros(10), desired, "smc") is None  # never crosses
    assert rmse_window_start(t + 3.0, measured, desired, "smc-ft", tb_s=5.0) == 8.0
    with pytest.raises(ValueError, match="tb_s"):
        rmse_window_start(t, measured, desired, "smc_ft")
    with pytest.raises(ValueError, match="unknown controller"):
        rmse_window_start(t, measured, desired, "lqr")


def test_u_rms_eq40():
    c = np.array([[1.0, -1.0, 0.0, 0.0, 0.5, 0.5],
                  [0.0, 0.0, 0.0, 0.0, -0.5, 0.5]])
    assert_allclose(u_rms(c), math.sqrt((1 + 1 + 4 * 0.25) / 12))
    assert_allclose(u_rms_per_thruster(c), [math.sqrt(0.5), math.sqrt(0.5), 0, 0, 0.5, 0.5])
    with pytest.raises(ValueError):
        u_rms(np.zeros(6))


def test_convergence_time():
    assert_allclose(convergence_time(T, ERR, band=1.0), 0.7)  # last excursion at 0.6
    assert_allclose(convergence_time(T, ERR, band=2.5), 0.2)
    assert convergence_time(T, ERR, band=10.0) == 0.0
    assert convergence_time(T, np.r_[ERR[:-1], 5.0], band=1.0) is None
    assert DEPTH_BAND_M == 0.02 and math.isclose(ANGLE_BAND_RAD, math.radians(2))
