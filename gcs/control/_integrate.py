"""Internal: conditional integration (anti-windup) shared by PID and SMC."""

from __future__ import annotations

import numpy as np


def deepens(d_tau: np.ndarray, tau: np.ndarray, limit: np.ndarray,
            saturated: np.ndarray) -> np.ndarray:
    """Axes where an integral increment that changes the output by ``d_tau`` would push
    further into saturation: the unclamped output ``tau`` is beyond ``limit`` (or the
    allocator reported the axis ``saturated``) and ``d_tau`` has the sign of ``tau``."""
    over = (np.abs(tau) > limit) | saturated
    return over & (d_tau * tau > 0.0)
