"""``estimator:`` — how the loop estimates depth, heave rate and heading rate.

The default is what the app always did (the differentiators of ``differentiator:``, paper
eq. 38); ``depth: kalman`` fuses the depth source with the IMU's vertical specific force in
:class:`gcs.control.estimators.DepthKalman`; ``yaw_rate: gyro`` takes the heading rate from
the vehicle's gyro (ATTITUDE.yawspeed) instead of differentiating the heading.
"""

from __future__ import annotations

from typing import Annotated, Literal

from pydantic import Field
from pydantic.dataclasses import dataclass

from gcs.profile.models import CONFIG, STRICT, NonNeg, Positive, Section, expect

DelayOrNone = Annotated[float | None, STRICT, Field(ge=0, le=1), expect("a number in [0, 1] or null")]


@dataclass(frozen=True, config=CONFIG)
class EstimatorConfig(Section):
    """``estimator:`` — ``depth``: differentiator (today's behaviour) or kalman; ``yaw_rate``:
    differentiator or gyro (ATTITUDE.yawspeed, rad/s); for the Kalman filter: ``imu``, the
    accelerometer message fused (none: a constant-velocity model), ``accel_noise`` (m/s^2,
    white-noise sigma of the vertical acceleration input per IMU sample: an assumption, ~10x
    a MEMS accelerometer's noise at 100 Hz to cover vibration and attitude error),
    ``accel_noise_no_imu`` (m/s^2, the spread of the unmodelled heave acceleration while no
    IMU sample comes: an assumption, ~2x the largest the thrusters give, 80 N / ~17 kg with
    added mass ~ 4.7 m/s^2), ``bias_walk`` (m/s^3, random walk of the accelerometer bias;
    0 = no bias state), ``depth_noise_m`` (m, sigma of one depth reading) and
    ``depth_delay_s`` (s, age of a depth reading when it is stamped; null = the source's
    default, :data:`gcs.control.estimators.DEFAULT_DELAY_S`)."""

    depth: Literal["differentiator", "kalman"] = "differentiator"
    yaw_rate: Literal["differentiator", "gyro"] = "differentiator"
    imu: Literal["none", "raw_imu", "scaled_imu2"] = "scaled_imu2"
    accel_noise: Positive = 0.5
    accel_noise_no_imu: Positive = 10.0
    bias_walk: NonNeg = 0.0
    depth_noise_m: Positive = 0.003
    depth_delay_s: DelayOrNone = None
