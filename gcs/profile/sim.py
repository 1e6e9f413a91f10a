"""``sim:`` — the world of dry runs, typed by the simulator's own parameters (the one place the profile's checks
meet :mod:`sitl.params`: the same mechanism, pydantic annotated types and model validators, on both sides)."""

from __future__ import annotations

import dataclasses
import math
from typing import Annotated, Any, Self

from pydantic import Field, ValidationInfo, field_serializer, field_validator, model_validator
from pydantic.dataclasses import dataclass

from gcs.profile.types import CONFIG, STRICT, Flag, Real, Section, expect, fail, radians, show
from sitl.params import BatteryVoltage, NonNegative, PositiveOrNone, SensorParams, ThrusterParams, Vec3, VehicleParams

#: simulator parameters written as the ``sim`` keys named here instead
_SET_ABOVE = {"depth_noise_sigma_m": "sim.depth_noise_m", "battery_voltage_v": "sim.battery_v"}


@dataclass(frozen=True, config=CONFIG)
class SimConfig(Section):
    """``sim:`` — the world of dry runs: start depth (m) and heading, battery (V), floor (m; None: open water), NED
    current (m/s) and its Gauss-Markov sigma, depth noise sigma (m), the simulator's own parameters, ``positioning``
    (a DVL: LOCAL_POSITION_NED only then), ``boot_elapsed_s`` (s powered on; 0: boots like the firmware) and
    ``boot_depth_m`` (m; where it was powered on, 0: at the surface; ArduSub takes its ground pressure there, so a
    boot at depth reads that depth as 0 until the vehicle is above it, sitl/ardusub/barometer.py)."""
    seed: Annotated[int, STRICT, Field(ge=0), expect("an integer >= 0")] = 0
    initial_depth_m: Real = 0.2
    initial_yaw_rad: Real = math.radians(240.0)
    battery_v: BatteryVoltage = 14.8
    floor_depth_m: PositiveOrNone = None
    current_ned_mps: Vec3 = (0.0, 0.0, 0.0)
    current_sigma_mps: NonNegative = 0.0
    depth_noise_m: NonNegative = 0.001
    vehicle: VehicleParams = VehicleParams()
    sensors: SensorParams = SensorParams()
    thrusters: ThrusterParams = ThrusterParams()
    positioning: Flag = False
    boot_elapsed_s: NonNegative = 0.0
    boot_depth_m: NonNegative = 0.0

    @field_validator("vehicle", "sensors", "thrusters", mode="before")
    @classmethod
    def _simulator_params(cls, value: Any, info: ValidationInfo) -> Any:
        if value is not None and not isinstance(value, (dict, VehicleParams, SensorParams, ThrusterParams)):
            fail(f"expected a mapping of simulator {info.field_name} parameters, got {show(value)}")
        for key, instead in _SET_ABOVE.items():
            if isinstance(value, dict) and key in value:  # one key for one thing
                fail(f"write {instead} instead", key)
        if isinstance(value, dict):  # the profile's rule: *_deg in YAML is *_rad in radians
            value = dict(radians(k, v) if k.endswith("_deg") else (k, v) for k, v in value.items())
        return {} if value is None else value

    @field_serializer("sensors", "thrusters")
    def _without_keys_set_above(self, value: SensorParams | ThrusterParams) -> dict[str, Any]:
        return {k: v for k, v in dataclasses.asdict(value).items() if k not in _SET_ABOVE}

    @model_validator(mode="after")
    def _above_floor(self) -> Self:
        if self.floor_depth_m is not None and self.initial_depth_m > self.floor_depth_m:
            fail(f"{self.initial_depth_m:g} m is below sim.floor_depth_m ({self.floor_depth_m:g} m)", "initial_depth_m")
        # the simulator's parameters hold what it is really given (frozen: set once, here)
        object.__setattr__(self, "sensors", dataclasses.replace(self.sensors, depth_noise_sigma_m=self.depth_noise_m))
        object.__setattr__(self, "thrusters", dataclasses.replace(self.thrusters, battery_voltage_v=self.battery_v))
        return self

