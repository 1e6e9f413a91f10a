"""A monitor of the depth readings' innovations: is the depth sensor still the one modelled?

Pure (no I/O, no clock): the estimator gives it, for each new depth reading, the innovation
``nu`` (m: the reading minus the estimate's prediction for the reading's time) and its
modelled variance ``s`` (m^2: the Kalman filter's ``P_zz + r``, or the differentiator
path's extrapolation, :func:`line_innovation`), and it answers whether to use the
reading. It judges the normalised innovation ``q = nu / sqrt(s)``, N(0, 1) for a
sensor that is what the estimator assumes:

- **spike**: ``|q| > spike_sigma`` — the reading is not used (one outlier must not move the
  estimate), and counted;
- **a run of spikes**: ``spike_run`` spikes in a row is a fault: *jumped* when they agree
  with each other (their spread within :data:`AGREE_SIGMA` modelled sigmas, as good readings
  agree: an offset or a step of the sensor), else *noisy* (the firmware
  SITL's ±0.2 m baro read 3 spikes of one sign after a noisy first reading: noise, not a
  jump). During a run each reading is judged against the ``s`` of its first one: the
  Kalman filter's prediction variance grows while no reading is used, and a jump must not
  become believable only because the filter has gone without readings for a while;
- **noisy**: the RMS of ``q`` over the last ``window`` readings above ``noisy_ratio`` (a
  spike counts as ``spike_sigma``: frequent spikes make a noisy sensor, one does not).

A fault holds for the rest of the mission (:attr:`DepthHealth.fault`: one fixed reason; a
sensor that went bad once is not trusted again by itself); from then on every reading is
used (heave is neutral: the estimate follows the sensor rather than dead-reckon away). A
sensor that freezes is the supervisor's existing ``safety.depth_frozen_s`` rule (the same
value repeated while messages arrive), not this monitor's: the estimator does not judge a
repeated value (it says nothing new of the noise), so a stuck sensor has one reason.

Thresholds: the profile's ``estimator.health`` (:class:`gcs.profile.DepthHealthConfig`).
"""

from __future__ import annotations

import math
from collections import deque

__all__ = ["AGREE_SIGMA", "DepthHealth", "line_innovation"]

#: a run of spikes whose spread is within this many of its first reading's sigma is a jump
AGREE_SIGMA = 3.0


def line_innovation(a: tuple[float, float], b: tuple[float, float], t_s: float, depth_m: float, r_m2: float,
                    accel_m_s2: float = 5.0) -> tuple[float, float]:
    """The differentiator path's innovation (m) and its variance (m^2): the reading ``depth_m``
    at ``t_s`` against the line through the last two readings used, ``a`` and ``b`` ((s, m),
    ``a`` first). Not the differentiator's derivative: it lags whenever the vehicle outruns its
    Lipschitz bound, as the paper's profiles do.

    Variance ``r (1 + (1 + k)^2 + k^2) + (A (t - t1) (t - t0) / 6)^2``: ``r`` the modelled noise
    of each of the three readings (``estimator.depth_noise_m^2``), ``k`` the extrapolation's
    ratio of intervals; the motion's error ``a (t - t1) (t - t0) / 2`` with ``|a|`` up to ``A``
    (5 m/s^2: full vertical thrust, 80 N on ~17 kg with added mass) taken as 3 sigma (the
    shipped profiles' dry runs reach 4.6 m/s^2 at most, 2 m/s^2 at the 99th percentile).
    """
    k = (t_s - b[0]) / (b[0] - a[0])
    h = accel_m_s2 / 6.0 * (t_s - b[0]) * (t_s - a[0])
    return depth_m - (b[1] + k * (b[1] - a[1])), r_m2 * (1.0 + (1.0 + k) ** 2 + k * k) + h * h


class DepthHealth:
    """The innovation monitor of one depth stream (see the module docstring).

    Parameters
    ----------
    window : int
        Readings over which the noise is judged.
    noisy_ratio : float
        RMS of the normalised innovations above which the sensor is noisy (inf: off).
    spike_sigma : float
        ``|nu| / sqrt(s)`` above which one reading is a spike (inf: off).
    spike_run : int
        Spikes in a row that make a fault.
    """

    def __init__(self, window: int = 20, noisy_ratio: float = 4.0, spike_sigma: float = 8.0,
                 spike_run: int = 3) -> None:
        if window < 2 or spike_run < 1 or not noisy_ratio > 0 or not spike_sigma > 0:
            raise ValueError("window >= 2, spike_run >= 1, noisy_ratio and spike_sigma > 0")
        self.window, self.noisy_ratio = window, noisy_ratio
        self.spike_sigma, self.spike_run = spike_sigma, spike_run
        self.fault: str | None = None  #: the fault's reason, once there is one (held)
        self.rejected = 0  #: readings not used (spikes)
        self.judged = 0  #: readings judged
        self._q2: deque[float] = deque(maxlen=window)
        self._sum_q2 = 0.0
        self._run: list[float] = []  # the innovations (m) of the current run of spikes
        self._run_sigma = 0.0  # sqrt(s) at the run's first reading (m)

    def judge(self, nu_m: float, s_m2: float) -> bool:
        """One reading's innovation ``nu_m`` (m) and its modelled variance ``s_m2`` (m^2):
        True when the estimator may use the reading."""
        self.judged += 1
        if self.fault is not None:
            # heave is neutral for good: follow the sensor rather than dead-reckon away from it
            return True
        sigma = math.sqrt(s_m2) if s_m2 > 0.0 else 1e-9
        if self._run:
            sigma = min(sigma, self._run_sigma)
        q = nu_m / sigma
        spike = not abs(q) <= self.spike_sigma  # (a NaN innovation is a spike too)
        # a spike counts in the noise window at the spike threshold: one does not make the
        # sensor noisy, (noisy_ratio / spike_sigma)^2 of the window do (a quarter by default)
        q2 = self.spike_sigma**2 if spike else q * q
        if len(self._q2) == self.window:
            self._sum_q2 -= self._q2[0]
        self._q2.append(q2)
        self._sum_q2 += q2
        if spike:
            if not self._run:
                self._run_sigma = sigma
            self._run.append(nu_m)
            self.rejected += 1
            if len(self._run) >= self.spike_run:
                self.fault = self._run_fault(self._run)
                return True
        else:
            self._run.clear()
        if len(self._q2) == self.window:
            rms = math.sqrt(max(self._sum_q2, 0.0) / self.window)
            if rms > self.noisy_ratio:
                self.fault = f"depth noisy (innovations {rms:.0f}x their modelled sigma over {self.window} readings)"
                return True
        return not spike

    def _run_fault(self, run: list[float]) -> str:
        n = len(run)
        mean = sum(run) / n
        spread = math.sqrt(sum((v - mean) ** 2 for v in run) / n)
        # they agree as good readings do with each other: a 3-sigma spread (a noisy sensor's
        # spikes scatter by their own, larger sigma; spike_sigma is too wide a gate for that
        # once the filter weighs a reading less, e.g. depth_noise_m 0.006)
        if spread <= AGREE_SIGMA * self._run_sigma:
            return f"depth jumped ({mean * 100:+.0f} cm, {n} readings in a row)"
        ratio = math.sqrt(sum(v * v for v in run) / n) / self._run_sigma
        return f"depth noisy ({n} readings in a row {ratio:.0f}x their modelled sigma off)"
