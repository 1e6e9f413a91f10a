"""Simulated sensors: a Bar30-like pressure/depth sensor and a BNO055-like IMU.

Each sensor samples the truth at its own rate (the first sample at t = 0), adds seeded
white noise and keeps its latest ``Sample(t_s, value)``, stamped with the simulated time
at which it was taken. Depth: pressure = surface + rho g depth (+ noise), the reported
depth is quantised to the sensor's resolution (about 2 mm for an MS5837-30BA), and the
pressure is the one matching the reported depth (what the Bar30 would read). Above the
surface the sensor reads the surface pressure (depth 0). Attitude: roll, pitch, yaw with
yaw in (-pi, pi] (rad); gyro: body rates p, q, r (rad/s).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Generic, NamedTuple, TypeVar

import numpy as np

from sitl.angles import wrap_pi
from sitl.params import GRAVITY_M_S2, EnvParams, SensorParams

__all__ = ["Sample", "Sensors", "Vec3"]

V = TypeVar("V")
Vec3 = tuple[float, float, float]  #: roll, pitch, yaw (rad) or p, q, r (rad/s)

_BLOCK = 256


class Sample(NamedTuple, Generic[V]):
    """One sensor reading: simulated time of the sample (s) and its value."""

    t_s: float
    value: V


class _Normals:
    """Standard normals from a Generator, drawn in blocks (one numpy call per block)."""

    def __init__(self, rng: np.random.Generator, width: int) -> None:
        self._rng, self._width = rng, width
        self._buf: list[list[float]] = []

    def next(self) -> list[float]:
        if not self._buf:
            self._buf = self._rng.standard_normal((_BLOCK, self._width)).tolist()
        return self._buf.pop()


class Sensors:
    """Depth/pressure and IMU sampled at their own rates.

    Parameters
    ----------
    params : SensorParams
    env : EnvParams
        Water density and surface pressure for the pressure model.
    rng_depth, rng_imu : numpy.random.Generator
        Separate streams, so changing one sensor's rate leaves the other's noise unchanged.
    """

    def __init__(self, params: SensorParams | None = None, env: EnvParams | None = None,
                 rng_depth: np.random.Generator | None = None,
                 rng_imu: np.random.Generator | None = None) -> None:
        self.params = params or SensorParams()
        self.env = env or EnvParams()
        self._rho_g = self.env.water_density_kg_m3 * GRAVITY_M_S2
        self._n_depth = _Normals(rng_depth if rng_depth is not None else np.random.default_rng(1), 1)
        self._n_imu = _Normals(rng_imu if rng_imu is not None else np.random.default_rng(2), 6)
        self._depth_k = 0  # index of the next depth sample, due at k / rate
        self._imu_k = 0
        self._depth: Sample[float] | None = None
        self._pressure_pa: Sample[float] | None = None
        self._attitude: Sample[Vec3] | None = None
        self._gyro: Sample[Vec3] | None = None

    # The latest samples; reading one before the first ``update`` is a programming error.
    @property
    def depth(self) -> Sample[float]:
        """Latest depth (m, +down, quantised)."""
        return _taken(self._depth, "depth")

    @property
    def pressure_pa(self) -> Sample[float]:
        """Latest absolute pressure (Pa), matching the reported depth."""
        return _taken(self._pressure_pa, "pressure_pa")

    @property
    def attitude(self) -> Sample[Vec3]:
        """Latest roll, pitch, yaw (rad, each in (-pi, pi])."""
        return _taken(self._attitude, "attitude")

    @property
    def gyro(self) -> Sample[Vec3]:
        """Latest body rates p, q, r (rad/s)."""
        return _taken(self._gyro, "gyro")

    def update(self, t_s: float, eta: Sequence[float], nu: Sequence[float]) -> None:
        """Take any samples due at or before ``t_s`` (called after each physics step).

        Parameters
        ----------
        t_s : float
            Simulated time of the state (s).
        eta, nu : sequence of 6 floats
            True pose and body velocity.
        """
        eps = 1e-9
        p = self.params
        if t_s + eps >= self._depth_k / p.depth_rate_hz:
            self._sample_depth(t_s, eta[2])
            # skip samples a long step jumped over: one reading per call, stamped now
            self._depth_k = int(math.floor((t_s + eps) * p.depth_rate_hz)) + 1
        if t_s + eps >= self._imu_k / p.imu_rate_hz:
            self._sample_imu(t_s, eta, nu)
            self._imu_k = int(math.floor((t_s + eps) * p.imu_rate_hz)) + 1

    def _sample_depth(self, t_s: float, depth_m: float) -> None:
        p = self.params
        d = max(depth_m, 0.0) + p.depth_noise_sigma_m * self._n_depth.next()[0]
        d = max(d, 0.0)  # a pressure sensor in air reads the surface pressure
        if p.depth_resolution_m > 0.0:
            d = round(d / p.depth_resolution_m) * p.depth_resolution_m
        self._depth = Sample(t_s, d)
        self._pressure_pa = Sample(t_s, self.env.surface_pressure_pa + self._rho_g * d)

    def _sample_imu(self, t_s: float, eta: Sequence[float], nu: Sequence[float]) -> None:
        p = self.params
        n = self._n_imu.next()
        sa, sg = p.attitude_noise_sigma_rad, p.gyro_noise_sigma_rad_s
        att = (
            wrap_pi(eta[3] + sa * n[0]),
            wrap_pi(eta[4] + sa * n[1]),
            wrap_pi(eta[5] + sa * n[2]),
        )
        self._attitude = Sample(t_s, att)
        self._gyro = Sample(t_s, (nu[3] + sg * n[3], nu[4] + sg * n[4], nu[5] + sg * n[5]))


def _taken(sample: Sample[V] | None, name: str) -> Sample[V]:
    if sample is None:
        raise RuntimeError(f"sensors.{name}: no sample yet (update() has not run)")
    return sample
