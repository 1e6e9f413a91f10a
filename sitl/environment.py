"""Water environment of the simulator: density, surface pressure, floor and current.

NED world frame (z down). The current is a constant NED velocity plus, per axis, a
first-order Gauss-Markov process ``b_dot = -b / T + w`` (Fossen 2011, sec. 8.3) with
stationary standard deviation sigma, sampled exactly:
``b[k+1] = a b[k] + sigma sqrt(1 - a^2) n[k]``, ``a = exp(-h / T)``, n ~ N(0, 1), drawn from a
seeded numpy Generator so runs are repeatable.
"""

from __future__ import annotations

import math

import numpy as np

from sitl.params import GRAVITY_M_S2, EnvParams

__all__ = ["Environment"]

_BLOCK = 512  # normals drawn at a time: one numpy call per block keeps the per-step cost low


class Environment:
    """Current and water properties, advanced in time by the simulator.

    Parameters
    ----------
    params : EnvParams
    rng : numpy.random.Generator
        Source of the Gauss-Markov noise.
    """

    def __init__(self, params: EnvParams | None = None, rng: np.random.Generator | None = None) -> None:
        self.params = params or EnvParams()
        self._rng = rng if rng is not None else np.random.default_rng(0)
        self._const = tuple(self.params.current_ned_m_s)
        self._sigma = tuple(self.params.current_gm_sigma_m_s)
        self._gm_on = any(s > 0.0 for s in self._sigma)
        # Start the Gauss-Markov part in its stationary distribution (no start-up transient).
        self._gm = [s * float(self._rng.standard_normal()) if s > 0 else 0.0 for s in self._sigma]
        self._noise: list[list[float]] = []
        self._h: float | None = None  # the step the factors below were computed for (s)
        self._a = 1.0
        self._b: tuple[float, ...] = (0.0, 0.0, 0.0)

    @property
    def water_density_kg_m3(self) -> float:
        return self.params.water_density_kg_m3

    @property
    def surface_pressure_pa(self) -> float:
        return self.params.surface_pressure_pa

    @property
    def floor_depth_m(self) -> float | None:
        return self.params.floor_depth_m

    def pressure_pa(self, depth_m: float) -> float:
        """Absolute hydrostatic pressure (Pa) at ``depth_m`` (surface pressure above water)."""
        return self.params.surface_pressure_pa + self.params.water_density_kg_m3 * GRAVITY_M_S2 * max(depth_m, 0.0)

    def current_ned_m_s(self) -> tuple[float, float, float]:
        """Current water velocity, NED (m/s)."""
        c, g = self._const, self._gm
        return (c[0] + g[0], c[1] + g[1], c[2] + g[2])

    def advance(self, h: float) -> None:
        """Advance the Gauss-Markov current by ``h`` seconds."""
        if not self._gm_on:
            return
        if h != self._h:
            self._h = h
            self._a = math.exp(-h / self.params.current_gm_time_constant_s)
            k = math.sqrt(1.0 - self._a * self._a)
            self._b = tuple(s * k for s in self._sigma)
        if not self._noise:
            self._noise = self._rng.standard_normal((_BLOCK, 3)).tolist()
        n = self._noise.pop()
        a, b, g = self._a, self._b, self._gm
        self._gm = [a * g[0] + b[0] * n[0], a * g[1] + b[1] * n[1], a * g[2] + b[2] * n[2]]
