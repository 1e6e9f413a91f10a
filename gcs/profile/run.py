"""The sections of how a run goes: ``connection``, ``output``, ``loop``, ``mission``, ``safety``, ``logging``."""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from typing import Annotated, Any, Literal, Self

from pydantic import Field, field_validator, model_validator
from pydantic.dataclasses import dataclass

from gcs.link.endpoint import Endpoint, parse_endpoint
from gcs.profile.legs import Leg, legs_in_order
from gcs.profile.types import (
    CONFIG,
    STRICT,
    Flag,
    NonEmpty,
    NonNeg,
    Positive,
    PositiveInf,
    Real,
    Section,
    SysId,
    Voltage,
    expect,
    fail,
)

DepthSource = Literal["scaled_pressure2", "scaled_pressure", "global_position_int", "vfr_hud", "local_position_ned"]
MAX_RATE_HZ = 100.0  # above this the MAVLink link cannot carry the commands (one MANUAL_CONTROL per tick)


@dataclass(frozen=True, config=CONFIG)
class ConnectionConfig(Section):
    """``connection:`` — ``url`` (sitl, udpin:/udpout:/tcp:HOST:PORT, serial:PATH[:BAUD]), our ids, the vehicle's
    (None: the first submarine heartbeat's) and how long to wait for that heartbeat (s)."""
    url: str = "sitl"
    gcs_sysid: SysId = 255
    gcs_compid: Annotated[int, STRICT, Field(ge=0, le=255), expect("an integer in 0..255")] = 190
    vehicle_sysid: SysId | None = None
    heartbeat_timeout_s: Positive = 5.0

    @field_validator("url", mode="before")
    @classmethod
    def _url(cls, value: Any) -> str:
        try:
            parse_endpoint(value)
        except ValueError as err:
            fail(str(err))
        return str(value)

    @model_validator(mode="after")
    def _distinct_ids(self) -> Self:
        if self.vehicle_sysid is not None and self.vehicle_sysid == self.gcs_sysid:
            fail(f"equals connection.gcs_sysid ({self.gcs_sysid}); the GCS and the vehicle need distinct system ids",
                 "vehicle_sysid")
        return self

    @property
    def endpoint(self) -> Endpoint:
        """The parsed :attr:`url`."""
        return parse_endpoint(self.url)


@dataclass(frozen=True, config=CONFIG)
class OutputConfig(Section):
    """``output:`` — MANUAL_CONTROL or RC_CHANNELS_OVERRIDE, a scale on the axis commands, and the battery voltage
    the allocation's T200 curve is taken at: ``thrust_voltage: reported`` (default) follows the voltage the
    vehicle reports (SYS_STATUS, filtered, clamped to the tables' 12-16 V, :mod:`gcs.control.battery`) and falls
    back to ``battery_v`` (V) while the vehicle reports nothing usable; ``fixed`` always uses ``battery_v``."""
    mode: Literal["manual_control", "rc_override"] = "manual_control"
    max_thrust_fraction: Annotated[float, STRICT, Field(gt=0, le=1), expect("a number in (0, 1]")] = 1.0
    battery_v: Voltage = 14.8
    thrust_voltage: Literal["reported", "fixed"] = "reported"


@dataclass(frozen=True, config=CONFIG)
class LoopConfig(Section):
    """``loop:`` — the control rate, Hz (the paper ran at 10 Hz)."""
    rate_hz: Annotated[Positive, Field(le=MAX_RATE_HZ),
                       expect(f"a number in (0, {MAX_RATE_HZ:g}] (the link cannot carry more than {MAX_RATE_HZ:g} "
                              "Hz of commands)")] = 10.0
    trigger: Literal["fixed", "sample"] = "fixed"  # sample: a step on each new ATTITUDE (watchdog: fixed)

    @property
    def period_s(self) -> float:
        """Nominal loop period, s."""
        return 1.0 / self.rate_hz


@dataclass(frozen=True, config=CONFIG)
class MissionConfig(Section):
    """``mission:`` — how long the controlled run lasts (s; ``.inf``: until the operator stops it, a hold),
    arming, and the message giving depth (the Bar30: scaled_pressure2)."""
    duration_s: PositiveInf = 60.0
    arm: Flag = True
    disarm_at_end: Flag = True
    depth_source: DepthSource = "scaled_pressure2"
    ready_timeout_s: Positive = 30.0  # s to wait for the vehicle's EKF before refusing (gcs.runtime.readiness)
    legs: tuple[Leg, ...] = ()  # new targets at mission times, each reached at its t_b (issue 22)

    @model_validator(mode="after")
    def _legs_in_order(self) -> Self:
        legs_in_order(self.legs, self.duration_s)
        return self

    @property
    def length_text(self) -> str:
        """``60 s``, or ``until stopped`` for a hold (``.inf``)."""
        return "until stopped" if math.isinf(self.duration_s) else f"{self.duration_s:g} s"



@dataclass(frozen=True, config=CONFIG)
class SafetyConfig(Section):
    """``safety:`` — when to stop (s): heartbeat silence, depth / attitude age, identical depth readings (a stuck
    sensor; .inf = off), one-way latency (half the TIMESYNC round trip); the depth envelope (m, positive down)."""
    heartbeat_timeout_s: Positive = 2.0
    depth_stale_s: Positive = 0.5
    attitude_stale_s: Positive = 0.5
    depth_frozen_s: PositiveInf = 3.0
    max_latency_s: PositiveInf = 0.15
    min_depth_m: Real = -0.2
    max_depth_m: Real = 10.0
    # A stale or slow source is bad after ``stale_enter_periods`` control periods in a row, good after
    # ``stale_leave_periods``; below its minimum rate (Hz over 2 s of the vehicle's clock; 0 = not judged: another
    # station may change rates, README) it holds its axes neutral, and stops the mission after ``rate_restore_s``.
    stale_enter_periods: Annotated[int, STRICT, Field(ge=1, le=1000), expect("an integer in 1..1000")] = 2
    stale_leave_periods: Annotated[int, STRICT, Field(ge=1, le=1000), expect("an integer in 1..1000")] = 10
    min_attitude_rate_hz: NonNeg = 25.0
    min_depth_rate_hz: NonNeg = 20.0
    rate_restore_s: Positive = 3.0

    @model_validator(mode="wrap")
    @classmethod
    def _ordered(cls, data: Any, handler: Callable[[Any], Self]) -> Self:
        self = handler(data)  # the checked section beside the input: the key to blame is one that was written
        if self.min_depth_m >= self.max_depth_m:
            given = not isinstance(data, Mapping) or "min_depth_m" in data
            fail(f"min_depth_m ({self.min_depth_m:g} m) must be less than max_depth_m ({self.max_depth_m:g} m)",
                 "min_depth_m" if given else "max_depth_m")
        return self


@dataclass(frozen=True, config=CONFIG)
class LoggingConfig(Section):
    """``logging:`` — where run directories go (relative to the working directory) and whether to write a tlog."""
    dir: NonEmpty = "runs"
    tlog: Flag = True


