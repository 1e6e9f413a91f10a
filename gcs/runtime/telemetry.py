"""The loop's first stage: the newest samples from the vehicle facade, and how old they are.

:class:`Telemetry` reads the profile's depth source, the attitude, the position (x/y only),
the IMU sample the estimator fuses, and the arrival rates the supervisor judges, into one
:class:`Measurement` per step (see :mod:`gcs.runtime.stages` for the stages after it).
Units: SI (m, rad, s, Hz); times are clock s.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from gcs.runtime.streams import other_stations, stream_rates
from gcs.safety import RateReading
from gcs.vehicle import Attitude, Imu, PositionNED, Sample, Vehicle

__all__ = ["Measurement", "Telemetry"]


@dataclass(frozen=True, slots=True)
class Measurement:
    """The newest samples at one step and how old they are (s, clock time)."""

    now_s: float
    depth: Sample[float] | None
    attitude: Sample[Attitude] | None
    position: Sample[PositionNED] | None  #: None also when x/y are not flown
    flies_xy: bool
    link_age_s: float  #: see :meth:`gcs.vehicle.Vehicle.link_age`
    latency_s: float  #: the link's one-way latency (TIMESYNC)
    imu: Sample[Imu] | None = None  #: the IMU message the estimator fuses (None when it fuses none)
    #: arrival rates (Hz, over 2 s) of the attitude and depth messages, once their requested
    #: interval has had time to show (else empty: not judged), and who may be slowing them
    rates: tuple[RateReading, ...] = ()

    def _age(self, s: Sample[float] | Sample[Attitude] | Sample[PositionNED] | None) -> float:
        return math.inf if s is None else self.now_s - s.t_rx

    @property
    def depth_age_s(self) -> float:
        return self._age(self.depth)

    @property
    def attitude_age_s(self) -> float:
        return self._age(self.attitude)

    @property
    def position_age_s(self) -> float | None:
        """None when x/y are not flown (then position is not judged)."""
        return self._age(self.position) if self.flies_xy else None

    @property
    def depth_m(self) -> float | None:
        d = self.depth
        return float(d.value) if d is not None and math.isfinite(d.value) else None


class Telemetry:
    """Reads the vehicle facade: the profile's depth source, attitude, position (x/y only)."""

    def __init__(self, vehicle: Vehicle, depth_source: str, flies_xy: bool, imu_source: str | None = None) -> None:
        self.vehicle = vehicle
        self.depth_source = depth_source
        self.flies_xy = flies_xy
        self.imu_source = imu_source  #: "raw_imu" / "scaled_imu2" when the estimator fuses one
        #: per requested message over the flight, sampled every RATE_SAMPLE_S: (requested Hz,
        #: lowest seen Hz, sum of seen Hz, samples) -- metrics.json's ``link.rates_hz``
        self.rate_log: dict[str, tuple[float, float, float, int]] = {}
        self._rate_sampled = -math.inf
        self._readings: tuple[RateReading, ...] | None = None  # for the next step (after_command)

    RATE_SAMPLE_S = 0.5

    def rates_summary(self) -> dict[str, dict[str, float]]:
        """Message -> requested_hz, seen_hz (mean over the flight), min_seen_hz."""
        return {name: {"requested_hz": asked, "seen_hz": total / n, "min_seen_hz": low}
                for name, (asked, low, total, n) in sorted(self.rate_log.items())}

    def read(self) -> Measurement:
        """The newest samples now. The rate readings are those :meth:`after_command` took at the
        end of the previous step (rates over a 2 s window do not move in one period, and
        reading them costs more than the rest of this stage: off the command's path)."""
        v = self.vehicle
        now = v.clock.now()
        imu = v.tm.imu.get(self.imu_source) if self.imu_source else None
        rates = self._readings if self._readings is not None else self._rates(now)
        return Measurement(now, v.depth(self.depth_source), v.tm.attitude,
                           v.tm.position_ned if self.flies_xy else None, self.flies_xy, v.link_age(), v.latency_s,
                           imu, rates)

    def after_command(self, now: float) -> None:
        """After the step's command is written, at ``now`` (clock s, the step's): the rate
        readings for the next step, and :attr:`rate_log` sampled every :attr:`RATE_SAMPLE_S`
        (for the logs only)."""
        self._readings = self._rates(now)
        if now - self._rate_sampled < self.RATE_SAMPLE_S:
            return
        self._rate_sampled = now
        for r in stream_rates(self.vehicle, now).values():
            _, low, total, n = self.rate_log.get(r.name, (0.0, math.inf, 0.0, 0))
            self.rate_log[r.name] = (r.requested_hz, min(low, r.seen_hz), total + r.seen_hz, n + 1)

    def _rates(self, now: float) -> tuple[RateReading, ...]:
        v = self.vehicle
        out = []
        for source, name in (("attitude", "ATTITUDE"), ("depth", self.depth_source.upper())):
            asked = v.requested.get(name)
            # a window after the request (and a little): the window no longer holds the old rate
            if asked is not None and now - asked[1] >= v.rates.window_s + 0.5:
                rate = v.rates.rate_hz(name, now)
                out.append(RateReading(source, name, rate, self._cause(name, now) if rate < asked[0] / 2 else ""))
        return tuple(out)

    def _cause(self, name: str, now: float) -> str:
        """Why ``name`` may be slow: another station, when the other streams we asked for are slow
        too (a REQUEST_DATA_STREAM changes them all); else nothing is guessed (one sensor)."""
        others = [r for r in stream_rates(self.vehicle, now).values() if r.name != name]
        if any(r.seen_hz < r.requested_hz / 2 for r in others):
            return other_stations(self.vehicle.link.stations, now)
        return ""

    def servo_and_battery(self) -> tuple[tuple[int | None, ...], float | None]:
        """The vehicle's six servo outputs (us) and battery voltage (V), as last reported."""
        tm = self.vehicle.tm
        pwm: tuple[int | None, ...] = tm.servo_pwm.value if tm.servo_pwm else (None,) * 6
        return pwm, (tm.battery.value.voltage_v if tm.battery else None)
