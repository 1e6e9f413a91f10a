"""Simulated sensors of a stock BlueROV2: the Bar30, the IMU/AHRS and (with positioning) a DVL.

Each sensor samples the truth at its own rate (the first sample at t = 0), adds seeded
noise and keeps its latest ``Sample(t_s, value)``, stamped with the simulated time at which
it was taken. The figures, their sources and which are assumptions are in
:class:`sitl.params.SensorParams` (and ``docs/sensor-models.md``).

- Bar30: each conversion (``depth_rate_hz``) is pressure = surface + rho g depth + noise,
  quantised to the driver's resolution; ``depth_publish_rate_hz`` times a second the mean
  of the conversions since the last publication is published, as ArduSub's 10 Hz
  ``barometer.update()`` does (:class:`sitl.params.SensorParams`); the reported depth is the
  one matching that pressure. Above the surface it reads the surface pressure (depth 0).
  The faults (noisy, frozen, offset, spikes) act from their times on.
- AHRS: roll, pitch, yaw (yaw in (-pi, pi]) with white noise and a slowly varying
  (Gauss-Markov) yaw bias; gyro p, q, r (rad/s) with a constant bias and white noise;
  accelerometer: the specific force in the body frame, gravity included (m/s^2; -g on z
  at rest, as RAW_IMU's -1000 mG), with a constant bias and white noise.
- DVL: body velocity over ground (m/s) with white noise; a lost ping keeps ``None``.
- ``delay_s``: every sensor samples the truth of ``delay_s`` earlier (plant variation).
"""

from __future__ import annotations

import math
from collections import deque
from collections.abc import Sequence
from typing import Generic, NamedTuple, TypeVar

import numpy as np

from sitl.angles import wrap_pi
from sitl.params import GRAVITY_M_S2, EnvParams, SensorParams

__all__ = ["Sample", "Sensors", "Vec3"]

V = TypeVar("V")
Vec3 = tuple[float, float, float]  #: roll, pitch, yaw (rad), p, q, r (rad/s) or x, y, z

_BLOCK = 256
_EPS = 1e-9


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


class _Clock:
    """Samples due at k / rate (k = 0, 1, ...); a long step that skips some takes one.

    ``next_s`` is public so the caller's hot path compares a float before calling ``take``.
    """

    def __init__(self, rate_hz: float) -> None:
        self.rate_hz, self.next_s = rate_hz, 0.0

    def take(self, t_s: float) -> None:
        self.next_s = (int(math.floor((t_s + _EPS) * self.rate_hz)) + 1) / self.rate_hz


class Sensors:
    """Bar30, IMU/AHRS and DVL sampled at their own rates.

    Parameters
    ----------
    params : SensorParams
    env : EnvParams
        Water density and surface pressure for the pressure model.
    rng_depth, rng_imu, rng_dvl : numpy.random.Generator
        Separate streams, so changing one sensor's rate leaves the others' noise unchanged
        (the IMU biases are drawn first from ``rng_imu``).
    """

    def __init__(self, params: SensorParams | None = None, env: EnvParams | None = None,
                 rng_depth: np.random.Generator | None = None,
                 rng_imu: np.random.Generator | None = None,
                 rng_dvl: np.random.Generator | None = None) -> None:
        p = self.params = params or SensorParams()
        self.env = env or EnvParams()
        self._rho_g = self.env.water_density_kg_m3 * GRAVITY_M_S2
        rng_imu = rng_imu if rng_imu is not None else np.random.default_rng(2)
        b = rng_imu.standard_normal(7).tolist()
        self.gyro_bias_rad_s: Vec3 = (p.gyro_bias_sigma_rad_s * b[0], p.gyro_bias_sigma_rad_s * b[1],
                                      p.gyro_bias_sigma_rad_s * b[2])
        self.accel_bias_m_s2: Vec3 = (p.accel_bias_sigma_m_s2 * b[3], p.accel_bias_sigma_m_s2 * b[4],
                                      p.accel_bias_sigma_m_s2 * b[5])
        self._yaw_bias = p.yaw_bias_sigma_rad * b[6]
        rng_depth = rng_depth if rng_depth is not None else np.random.default_rng(1)
        self._n_depth = _Normals(rng_depth, 1)
        # the spikes' own stream: spawning draws nothing from the noise's, so the noise is the
        # same with and without them (and nothing is spawned while they are off)
        self._rng_spike = None if p.depth_spike_from_s is None else rng_depth.spawn(1)[0]
        self._spikes_left = p.depth_spike_count if p.depth_spike_count > 0 else -1
        self._n_imu = _Normals(rng_imu, 10)
        self._n_dvl = _Normals(rng_dvl if rng_dvl is not None else np.random.default_rng(3), 4)
        a = math.exp(-1.0 / (p.imu_rate_hz * p.yaw_bias_time_constant_s))  # Gauss-Markov step
        self._gm_a, self._gm_k = a, p.yaw_bias_sigma_rad * math.sqrt(1.0 - a * a)
        self._depth_clock = _Clock(p.depth_rate_hz)
        self._publish_clock = _Clock(p.depth_publish_rate_hz)
        # the driver's accumulator: conversions since the last publication (sum of Pa, of times, count)
        self._acc_pa, self._acc_t, self._acc_n = 0.0, 0.0, 0
        #: the mean time (s) of the conversions in the latest published value: what it describes
        #: (an estimator fusing it at its age uses this; the published stamp is ``depth.t_s``)
        self.depth_taken_s = 0.0
        self._imu_clock = _Clock(p.imu_rate_hz)
        self._dvl_clock = _Clock(p.dvl_rate_hz)
        self._history: deque[tuple[float, list[float], list[float]]] = deque()
        # (t, nu) at the previous IMU sample: the accelerometer's dv/dt is the mean over the
        # IMU period (as an IMU's internal filter averages)
        self._prev: tuple[float, list[float]] | None = None
        # latest readings as plain tuples (the hot path builds no Sample): Bar30 (t, Pa, m);
        # IMU (t, attitude, gyro, accel, down speed)
        self._bar30: tuple[float, float, float] | None = None
        self._imu: tuple[float, Vec3, Vec3, Vec3, float] | None = None
        self._dvl: Sample[Vec3 | None] | None = None

    # The latest samples; reading one before the first ``update`` is a programming error.
    @property
    def depth(self) -> Sample[float]:
        """Latest Bar30 depth (m, +down), the one matching the quantised pressure."""
        b = _taken(self._bar30, "depth")
        return Sample(b[0], b[2])

    @property
    def pressure_pa(self) -> Sample[float]:
        """Latest Bar30 absolute pressure (Pa), quantised."""
        b = _taken(self._bar30, "pressure_pa")
        return Sample(b[0], b[1])

    @property
    def attitude(self) -> Sample[Vec3]:
        """Latest AHRS roll, pitch, yaw (rad, each in (-pi, pi])."""
        m = _taken(self._imu, "attitude")
        return Sample(m[0], m[1])

    @property
    def gyro(self) -> Sample[Vec3]:
        """Latest body rates p, q, r (rad/s), bias included."""
        m = _taken(self._imu, "gyro")
        return Sample(m[0], m[2])

    @property
    def accel(self) -> Sample[Vec3]:
        """Latest specific force in the body frame (m/s^2, gravity included), bias included."""
        m = _taken(self._imu, "accel")
        return Sample(m[0], m[3])

    @property
    def dvl(self) -> Sample[Vec3 | None]:
        """Latest DVL ping: body velocity over ground (m/s), None for a lost ping."""
        return _taken(self._dvl, "dvl")

    @property
    def down_speed_m_s(self) -> Sample[float]:
        """Vertical speed (m/s, +down) at the IMU's rate and delay: the EKF's velocity."""
        m = _taken(self._imu, "down_speed_m_s")
        return Sample(m[0], m[4])

    def update(self, t_s: float, eta: Sequence[float], nu: Sequence[float]) -> None:
        """Take any samples due at or before ``t_s`` (called after each physics step).

        Parameters
        ----------
        t_s : float
            Simulated time of the state (s).
        eta, nu : sequence of 6 floats
            True pose and body velocity.
        """
        p = self.params
        if p.delay_s > 0.0:
            hist = self._history
            hist.append((t_s, list(eta), list(nu)))
            t_seen = t_s - p.delay_s
            while len(hist) > 1 and hist[1][0] <= t_seen + _EPS:
                hist.popleft()
            _t, eta, nu = hist[0]
        t = t_s + _EPS
        if t >= self._depth_clock.next_s:
            self._depth_clock.take(t_s)
            self._convert_depth(t_s, eta[2])
        if t >= self._publish_clock.next_s:  # after the conversion of the same instant: it counts
            self._publish_clock.take(t_s)
            self._publish_depth(t_s)
        if t >= self._imu_clock.next_s:
            self._imu_clock.take(t_s)
            self._sample_imu(t_s, eta, nu, self._prev)
            self._prev = (t_s, list(nu))
        if t >= self._dvl_clock.next_s:
            self._dvl_clock.take(t_s)
            self._sample_dvl(t_s, nu)

    def _convert_depth(self, t_s: float, depth_m: float) -> None:
        """One conversion of the driver, into its accumulator."""
        p = self.params
        surface = self.env.surface_pressure_pa
        noisy = p.depth_noisy_from_s is not None and t_s >= p.depth_noisy_from_s
        sigma = p.depth_noisy_sigma_m if noisy else p.depth_noise_sigma_m
        pa = surface + self._rho_g * (max(depth_m, 0.0) + sigma * self._n_depth.next()[0])
        pa = max(pa, surface)  # a pressure sensor in air reads the surface pressure
        if p.pressure_resolution_pa > 0.0:
            pa = round(pa / p.pressure_resolution_pa) * p.pressure_resolution_pa
        self._acc_pa += pa
        self._acc_t += t_s
        self._acc_n += 1

    def _publish_depth(self, t_s: float) -> None:
        """The frontend's update: the mean of the conversions since the last one (none: the
        last value stays), with the faults due at ``t_s``."""
        if self._acc_n == 0:
            return
        p = self.params
        n = self._acc_n
        pa = self._acc_pa if n == 1 else self._acc_pa / n
        taken = self._acc_t / n
        self._acc_pa, self._acc_t, self._acc_n = 0.0, 0.0, 0
        last = self._bar30
        if last is not None and p.depth_frozen_from_s is not None and t_s >= p.depth_frozen_from_s:
            pa = last[1]
        else:
            self.depth_taken_s = taken
            extra = 0.0
            if p.depth_offset_from_s is not None and t_s >= p.depth_offset_from_s:
                extra += p.depth_offset_m
            rng = self._rng_spike
            if rng is not None and self._spikes_left != 0 and t_s >= (p.depth_spike_from_s or 0.0):
                u, sign = rng.random(2).tolist()
                if u < p.depth_spike_rate_hz / p.depth_publish_rate_hz:
                    extra += p.depth_spike_size_m if sign < 0.5 else -p.depth_spike_size_m
                    self._spikes_left -= 1
            if extra:
                pa = max(pa + self._rho_g * extra, self.env.surface_pressure_pa)
        surface = self.env.surface_pressure_pa
        self._bar30 = (t_s, pa, max(0.0, (pa - surface) / self._rho_g))

    def _sample_imu(self, t_s: float, eta: Sequence[float], nu: Sequence[float],
                    prev: tuple[float, list[float]] | None) -> None:
        p = self.params
        n = self._n_imu.next()
        self._yaw_bias = self._gm_a * self._yaw_bias + self._gm_k * n[9]
        sa = p.attitude_noise_sigma_rad
        phi, theta = eta[3], eta[4]
        att = (wrap_pi(phi + sa * n[0]), wrap_pi(theta + sa * n[1]),
               wrap_pi(eta[5] + self._yaw_bias + p.yaw_noise_sigma_rad * n[2]))
        sg, bg = p.gyro_noise_sigma_rad_s, self.gyro_bias_rad_s
        u, v, w, pr, qr, rr = nu[0], nu[1], nu[2], nu[3], nu[4], nu[5]
        gyro = (pr + bg[0] + sg * n[3], qr + bg[1] + sg * n[4], rr + bg[2] + sg * n[5])
        if prev is None or t_s - prev[0] <= 0.0:
            du = dv = dw = 0.0
        else:
            h = t_s - prev[0]
            du, dv, dw = (u - prev[1][0]) / h, (v - prev[1][1]) / h, (w - prev[1][2]) / h
        cphi, sphi, cth, sth = math.cos(phi), math.sin(phi), math.cos(theta), math.sin(theta)
        g = GRAVITY_M_S2
        sf, ba = p.accel_noise_sigma_m_s2, self.accel_bias_m_s2
        # specific force = dv/dt + omega x v - R^T g (body frame)
        fx = du + qr * w - rr * v + g * sth
        fy = dv + rr * u - pr * w - g * sphi * cth
        fz = dw + pr * v - qr * u - g * cphi * cth
        self._imu = (t_s, att, gyro, (fx + ba[0] + sf * n[6], fy + ba[1] + sf * n[7], fz + ba[2] + sf * n[8]),
                     -sth * u + cth * sphi * v + cth * cphi * w)

    def _sample_dvl(self, t_s: float, nu: Sequence[float]) -> None:
        p = self.params
        n = self._n_dvl.next()
        if p.dvl_dropout_prob > 0.0 and 0.5 * (1.0 + math.erf(n[3] / math.sqrt(2.0))) < p.dvl_dropout_prob:
            self._dvl = Sample(t_s, None)
            return
        s = p.dvl_noise_sigma_m_s
        self._dvl = Sample(t_s, (nu[0] + s * n[0], nu[1] + s * n[1], nu[2] + s * n[2]))


def _taken(sample: V | None, name: str) -> V:
    if sample is None:
        raise RuntimeError(f"sensors.{name}: no sample yet (update() has not run)")
    return sample
