"""The simulator's one angle-wrapping function (rad)."""

from __future__ import annotations

import math

__all__ = ["wrap_pi"]


def wrap_pi(angle_rad: float) -> float:
    """Wrap an angle to (-pi, pi] (rad)."""
    a = math.fmod(angle_rad + math.pi, 2.0 * math.pi)
    if a <= 0.0:
        a += 2.0 * math.pi
    return a - math.pi
