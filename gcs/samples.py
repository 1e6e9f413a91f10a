"""Typed telemetry records: one value per MAVLink message the app reads, SI units.

:class:`Sample` pairs a value with its vehicle time (s since boot) and local receive time
(clock s). The records are plain frozen dataclasses so the loop's stages and tests can build
them without a link; :class:`gcs.vehicle.Vehicle` fills them from pymavlink messages.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Generic, TypeVar

from gcs.link.codec import mavlink

#: m/s^2 per mG: ArduPilot sends RAW_IMU / SCALED_IMU2 acceleration in milli-g with
#: g = GRAVITY_MSS = 9.80665 (GCS_MAVLink send_raw_imu / send_scaled_imu2).
MPS2_PER_MG = 9.80665e-3

#: EKF_STATUS_REPORT.flags the app needs before it flies: attitude, vertical velocity and
#: vertical (baro) position valid (ardupilotmega EKF_STATUS_FLAGS); EKF_UNINITIALIZED unset.
EKF_READY_FLAGS = mavlink.EKF_ATTITUDE | mavlink.EKF_VELOCITY_VERT | mavlink.EKF_POS_VERT_ABS
EKF_FLAG_NAMES = {mavlink.EKF_ATTITUDE: "attitude", mavlink.EKF_VELOCITY_VERT: "vertical velocity",
                  mavlink.EKF_POS_VERT_ABS: "vertical position"}

T = TypeVar("T")


@dataclass(frozen=True)
class Sample(Generic[T]):
    """One telemetry value with its vehicle time (s since boot) and receive time (clock s)."""

    value: T
    t_vehicle_s: float
    t_rx: float


@dataclass(frozen=True)
class Heartbeat:
    """What a HEARTBEAT says of the vehicle's state."""

    armed: bool
    mode: int  #: ArduSub custom_mode (0 STABILIZE, 19 MANUAL, ...)
    system_status: int  #: MAV_STATE


@dataclass(frozen=True)
class Attitude:
    """ATTITUDE: Euler angles (rad, NED/body as in Fossen) and body rates (rad/s)."""

    roll_rad: float
    pitch_rad: float
    yaw_rad: float
    p_rad_s: float
    q_rad_s: float
    r_rad_s: float


@dataclass(frozen=True)
class PositionNED:
    """LOCAL_POSITION_NED position (m) from the vehicle's EKF origin (needs a DVL or similar)."""

    x_m: float
    y_m: float
    z_m: float


@dataclass(frozen=True)
class Battery:
    """SYS_STATUS battery: voltage (V), current (A, -0.01 = unknown), remaining (%, -1 = unknown)."""

    voltage_v: float
    current_a: float
    remaining_pct: int


@dataclass(frozen=True)
class Imu:
    """RAW_IMU / SCALED_IMU2: body specific force (m/s^2, FRD; (0, 0, -g) at rest) and body
    rates (rad/s). The messages give mG and mrad/s."""

    ax_mps2: float
    ay_mps2: float
    az_mps2: float
    p_rad_s: float
    q_rad_s: float
    r_rad_s: float

    @property
    def f_body_mps2(self) -> tuple[float, float, float]:
        return self.ax_mps2, self.ay_mps2, self.az_mps2


def imu_from(msg: Any) -> Imu:
    """An :class:`Imu` from a RAW_IMU or SCALED_IMU2 message (mG, mrad/s)."""
    g = MPS2_PER_MG
    return Imu(msg.xacc * g, msg.yacc * g, msg.zacc * g, msg.xgyro / 1e3, msg.ygyro / 1e3, msg.zgyro / 1e3)


@dataclass(frozen=True)
class EkfStatus:
    """EKF_STATUS_REPORT: the ``flags`` (ardupilotmega EKF_STATUS_FLAGS) and the normalised
    innovation test ratios ArduPilot reports as "variances" (dimensionless, < 1 passes)."""

    flags: int
    velocity_variance: float
    pos_vert_variance: float
    compass_variance: float

    @property
    def missing(self) -> tuple[str, ...]:
        """What the app needs and the EKF does not yet give (empty when ready)."""
        if self.flags & mavlink.EKF_UNINITIALIZED:
            return ("initialisation",)
        return tuple(name for bit, name in EKF_FLAG_NAMES.items() if not self.flags & bit)


@dataclass(frozen=True)
class SysHealth:
    """SYS_STATUS sensor bitmasks (MAV_SYS_STATUS_SENSOR): present, enabled, healthy."""

    present: int
    enabled: int
    health: int

    def unhealthy(self, bit: int) -> bool:
        """The sensor is present and enabled but not healthy."""
        return bool(self.present & self.enabled & bit) and not self.health & bit

    @property
    def ahrs_unhealthy(self) -> bool:
        return self.unhealthy(mavlink.MAV_SYS_STATUS_AHRS)
