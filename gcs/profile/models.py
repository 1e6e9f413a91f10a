"""The profile's sections as frozen pydantic dataclasses (units and equations in each docstring).

Validation order is field order; cross-section facts (driven axes, mission duration, loop
rate) are put in the validation context by the field that owns them, so the checks that
need them run after it.
"""

from __future__ import annotations

import math
from typing import Annotated, Any, ClassVar, Literal, Self, get_args

from pydantic import AfterValidator, BeforeValidator, Field, ValidationInfo, field_validator, model_validator
from pydantic.dataclasses import dataclass

from gcs.link.endpoint import Endpoint, parse_endpoint
from gcs.profile.fields import (
    AXES,
    AXIS_YAML,
    CONFIG,
    Default,
    Flag,
    NonNeg,
    Positive,
    PositiveInf,
    Real,
    Section,
    Vec6,
    choice,
    ctx,
    did_you_mean,
    fail,
    fmt,
    integer,
    number,
    per_axis,
    show,
    string,
    vec,
    whole,
    yaml_mode,
)
from sitl.params import BatteryVoltage, NonNegative, PositiveOrNone, Vec3, VehicleParams

ControllerType = Literal["pid", "asmc", "smcft"]
DepthSource = Literal["scaled_pressure2", "scaled_pressure", "global_position_int", "vfr_hud", "local_position_ned"]
CONTROLLER_TYPES: tuple[str, ...] = get_args(ControllerType)
DEPTH_SOURCES: tuple[str, ...] = get_args(DepthSource)
MAX_LOOP_RATE_HZ = 100.0
"""Above this the MAVLink link cannot carry the commands (one MANUAL_CONTROL per tick)."""

def _never(context: dict[str, Any]) -> bool:
    return False


def remember(key: str) -> AfterValidator:
    """Put the validated value in the context under ``key`` for the checks that follow (with
    :data:`CHECK_DEFAULT` so that the fact is there when the key is absent too)."""

    def keep(value: Any, info: ValidationInfo) -> Any:
        ctx(info)[key] = value
        return value

    return AfterValidator(keep)


CHECK_DEFAULT = Field(validate_default=True)



Gain = Annotated[Vec6, per_axis(False, needs=_never), AXIS_YAML]
DrivenGain = Annotated[Vec6, per_axis(False), AXIS_YAML]


@dataclass(frozen=True, config=CONFIG)
class ConnectionConfig(Section):
    """``connection:`` — ``url`` (``sitl``, ``udpin:HOST:PORT``, ``udpout:HOST:PORT``,
    ``tcp:HOST:PORT``, ``serial:PATH[:BAUD]``), our ``gcs_sysid`` 1..255 / ``gcs_compid``
    0..255, ``vehicle_sysid`` 1..255 or None (first submarine heartbeat), and
    ``heartbeat_timeout_s`` (s) to wait for the first heartbeat."""

    url: str = "sitl"
    gcs_sysid: Annotated[int, integer(1, 255)] = 255
    gcs_compid: Annotated[int, integer(0, 255)] = 190
    vehicle_sysid: Annotated[int | None, BeforeValidator(lambda v: v if v is None else whole(v, 1, 255))] = None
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
    """``output:`` — ``mode`` (MANUAL_CONTROL or RC_CHANNELS_OVERRIDE messages) and
    ``max_thrust_fraction``, a scale in (0, 1] on the axis commands."""

    mode: Annotated[Literal["manual_control", "rc_override"], choice(("manual_control", "rc_override"))] = \
        "manual_control"
    max_thrust_fraction: Annotated[float, number(0.0, 1.0, low_open=True)] = 1.0


@dataclass(frozen=True, config=CONFIG)
class LoopConfig(Section):
    """``loop:`` — ``rate_hz``, the control rate, Hz, in (0, 100] (the paper ran at 10 Hz)."""

    rate_hz: Annotated[Positive, remember("rate_hz"), CHECK_DEFAULT] = 10.0
    trigger: Annotated[Literal["fixed", "sample"], choice(("fixed", "sample"))] = "fixed"  # sample: on each ATTITUDE

    @field_validator("rate_hz")
    @classmethod
    def _carried(cls, value: float) -> float:
        if value > MAX_LOOP_RATE_HZ:
            fail(f"expected a number in (0, {MAX_LOOP_RATE_HZ:g}], got {show(value)}: the link cannot carry more "
                 f"than {MAX_LOOP_RATE_HZ:g} Hz of commands")
        return value

    @property
    def period_s(self) -> float:
        """Nominal loop period, s."""
        return 1.0 / self.rate_hz


@dataclass(frozen=True, config=CONFIG)
class MissionConfig(Section):
    """``mission:`` — ``duration_s`` of the controlled run (s, > 0), ``arm`` before and
    ``disarm_at_end``, and the MAVLink message giving depth (``scaled_pressure2`` = the Bar30)."""

    duration_s: Annotated[Positive, remember("duration_s"), CHECK_DEFAULT] = 60.0
    arm: Flag = True
    disarm_at_end: Flag = True
    depth_source: Annotated[DepthSource, choice(DEPTH_SOURCES)] = "scaled_pressure2"
    ready_timeout_s: Positive = 30.0  # s to wait for the vehicle's EKF before refusing (gcs.runtime.readiness)



@dataclass(frozen=True, config=CONFIG)
class PIDGains(Section):
    """``controller.pid:`` — eq. 33, tau = -kp e - ki ∫e dt - kd e_dot; per-axis gains >= 0:
    N/m, N/(m s), N s/m on x, y, z and N·m/rad, N·m/(rad s), N·m s/rad on the angles."""

    kp: Gain
    ki: Gain
    kd: Gain

    @model_validator(mode="after")
    def _some_demand(self, info: ValidationInfo) -> Self:
        for a in ctx(info).get("axes", ()):
            i = AXES.index(a)
            if self.kp[i] == self.ki[i] == self.kd[i] == 0:
                fail(f"kp, ki and kd are all 0 on controlled axis {a}: it would get no demand")
        return self


@dataclass(frozen=True, config=CONFIG)
class SMCGains(Section):
    """``controller.smc:`` — eq. 35-37, shared by the asymptotic SMC and SMC-FT: ``alpha``
    (eq. 22, 1/s; asmc only), ``kappa`` (eq. 23, 1/s), ``ki`` (eq. 25, units of S per s),
    ``kd`` (eq. 26, N s/m or N·m s/rad), ``switching`` sign (the paper) or sat with a
    ``boundary`` width phi in units of S (kept but unused with sign)."""

    ki: Gain
    kd: Annotated[Vec6, per_axis(False, why="; K_d = 0 gives no output"), AXIS_YAML]
    alpha: DrivenGain | None = None
    kappa: Annotated[Vec6, per_axis(True, fill=5.0), AXIS_YAML] = (5.0,) * 6
    switching: Annotated[Literal["sign", "sat"], choice(("sign", "sat"))] = "sign"
    boundary: Annotated[Vec6, per_axis(True, fill=1.0), AXIS_YAML] | None = None

    @model_validator(mode="after")
    def _required(self, info: ValidationInfo) -> Self:
        if self.alpha is None and ctx(info).get("type") == "asmc":
            fail("required when controller.type is asmc (the constant alpha, eq. 36)", "alpha")
        if self.boundary is None and self.switching == "sat" and yaml_mode(info):
            fail("required when controller.smc.switching is sat", "boundary")
        return self


_ALPHA_C = Default(z=10.0, roll=10.0, yaw=5.0)


@dataclass(frozen=True, config=CONFIG)
class TBGConfig(Section):
    """``controller.tbg:`` — the time-base generator gain alpha(t), eq. 27-29 (NOTES 1):
    ``alpha0`` > 0 (1 + eps, 0 < eps << 1), ``delta`` in (0, 1) (the paper: 0.001), and
    ``alpha_c``, the constant alpha after t_b, 1/s (the paper: 10 depth, 5 heading)."""

    yaml_defaults: ClassVar[dict[str, Default]] = {"alpha_c": _ALPHA_C}
    alpha0: Annotated[float, number(0.0, low_open=True, expected="a positive number (the paper uses 1 + eps, "
                                    "0 < eps << 1, e.g. 1.005)")] = 1.005
    delta: Annotated[float, number(0.0, 1.0, low_open=True, high_open=True)] = 0.001
    alpha_c: Annotated[Vec6, per_axis(False, needs=lambda c: c.get("type") == "smcft"), AXIS_YAML] = vec(_ALPHA_C)


_TAU_LIMIT = Default(z=80.0, roll=10.0, yaw=10.0)


def _axes(value: Any, info: ValidationInfo) -> tuple[str, ...]:
    if not isinstance(value, (list, tuple)):
        fail(f"expected a list of axis names ({', '.join(AXES)}), got {show(value)}")
    if not value:
        fail("expected at least one axis")
    for i, name in enumerate(value):
        if not isinstance(name, str) or name not in AXES:
            hint = did_you_mean(name, AXES) if isinstance(name, str) else ""
            fail(f"expected one of {', '.join(AXES)}, got {show(name)}{hint}", i)
        if name in value[:i]:
            fail(f"axis {name} is listed twice", i)
        if name == "pitch":
            fail("pitch cannot be controlled: the vectored BlueROV2 frame has no pitch authority (ArduSub's pitch "
                 "factors are all 0)", i)
    axes = tuple(a for a in AXES if a in value)
    ctx(info)["axes"] = axes  # for the per-axis checks that follow
    return axes


@dataclass(frozen=True, kw_only=True, config=CONFIG)
class ControllerConfig(Section):
    """``controller:`` — the law (pid, asmc, smcft), the DOF it drives (``axes``; the others
    get zero demand), ``t_b_s`` (SMC-FT convergence time t_b, s after the start; smcft only,
    >= two loop periods, <= mission.duration_s), ``tau_limit`` (per-axis clamp on tau, N or
    N·m, may be inf) and the gains of the law."""

    yaml_defaults: ClassVar[dict[str, Default]] = {"tau_limit": _TAU_LIMIT}
    type: Annotated[ControllerType, choice(CONTROLLER_TYPES), remember("type"), CHECK_DEFAULT]
    # first, and checked when defaulted too: the per-axis checks below read it
    axes: Annotated[tuple[str, ...], BeforeValidator(_axes), CHECK_DEFAULT] = ("z", "roll", "yaw")
    t_b_s: Positive | None = None
    tau_limit: Annotated[Vec6, per_axis(True, fill=math.inf, allow_inf=True), AXIS_YAML] = vec(_TAU_LIMIT, math.inf)
    pid: PIDGains | None = None
    smc: SMCGains | None = None
    tbg: TBGConfig = TBGConfig()

    @model_validator(mode="after")
    def _consistent(self, info: ValidationInfo) -> Self:
        c = ctx(info)
        if self.type == "smcft":
            if self.t_b_s is None:
                fail("required when controller.type is smcft (the convergence time t_b, s)", "t_b_s")
            if self.t_b_s > c.get("duration_s", math.inf):
                fail(f"{fmt(self.t_b_s)} s is longer than mission.duration_s ({fmt(c['duration_s'])} s)", "t_b_s")
            if "rate_hz" in c and self.t_b_s < 2.0 / c["rate_hz"]:
                fail(f"{fmt(self.t_b_s)} s is shorter than two loop periods at loop.rate_hz = {fmt(c['rate_hz'])} "
                     "(the time-base generator would not be sampled)", "t_b_s")
        elif self.t_b_s is not None:
            fail(f"only used by controller.type smcft, not {self.type} (remove it or set it to null)", "t_b_s")
        if self.pid is None and self.type == "pid":
            fail("required when controller.type is pid (kp, ki, kd)", "pid")
        if self.smc is None and self.type != "pid":
            fail(f"required when controller.type is {self.type} (kappa, ki, kd, ...)", "smc")
        return self

    @property
    def active(self) -> tuple[bool, ...]:
        """Per-DOF mask (DOF order): True where the controller drives the axis."""
        return tuple(a in self.axes for a in AXES)

    @property
    def axis_indices(self) -> tuple[int, ...]:
        """DOF indices (0..5) of :attr:`axes`."""
        return tuple(AXES.index(a) for a in self.axes)


_LIPSCHITZ = Default(z=1.0, roll=5.0, yaw=5.0)


@dataclass(frozen=True, config=CONFIG)
class DifferentiatorConfig(Section):
    """``differentiator:`` — how e_dot is estimated: ``levant`` (eq. 38) with ``lambda1`` > 0,
    ``lambda2`` > 1 (1.5 and 1.1 for L = 1, NOTES 9) scaled by L**0.5 and L, ``lipschitz`` L
    per axis (bound on |f''|, m/s^2 or rad/s^2); or ``euler`` (backward difference) with a
    first-order low-pass ``lowpass_tau_s`` (s). ``init``: first_sample or zero (the paper)."""

    yaml_defaults: ClassVar[dict[str, Default]] = {"lipschitz": _LIPSCHITZ}
    type: Annotated[Literal["levant", "euler"], choice(("levant", "euler")), remember("dtype"), CHECK_DEFAULT] = \
        "levant"
    lambda1: Positive = 1.5
    lambda2: Annotated[float, number(1.0, low_open=True, expected="a number > 1 (j1 must outrun a signal whose "
                                     "derivative is L-Lipschitz)")] = 1.1
    lipschitz: Annotated[Vec6, per_axis(True, fill=1.0, needs=lambda c: c.get("dtype") == "levant"), AXIS_YAML] = \
        vec(_LIPSCHITZ, 1.0)
    init: Annotated[Literal["first_sample", "zero"], choice(("first_sample", "zero"))] = "first_sample"
    lowpass_tau_s: NonNeg = 0.0

    @model_validator(mode="after")
    def _euler_only(self) -> Self:
        if self.lowpass_tau_s > 0 and self.type != "euler":
            fail(f"only used by differentiator.type euler, not {self.type} (set it to 0)", "lowpass_tau_s")
        return self


@dataclass(frozen=True, config=CONFIG)
class SafetyConfig(Section):
    """``safety:`` — when to stop (s, > 0): vehicle heartbeat silence, depth / attitude age,
    ``depth_frozen_s`` of identical depth readings (a stuck sensor; .inf = off), one-way link
    latency ``max_latency_s`` (half the TIMESYNC round trip); and the depth envelope, m
    (positive down), min < max, that depth references must stay inside."""

    heartbeat_timeout_s: Positive = 2.0
    depth_stale_s: Positive = 0.5
    attitude_stale_s: Positive = 0.5
    depth_frozen_s: PositiveInf = 3.0
    max_latency_s: PositiveInf = 0.15
    min_depth_m: Real = -0.2
    max_depth_m: Real = 10.0

    @model_validator(mode="after")
    def _ordered(self, info: ValidationInfo) -> Self:
        if self.min_depth_m >= self.max_depth_m:
            given = not yaml_mode(info) or "min_depth_m" in ctx(info).get("safety_keys", ("min_depth_m",))
            fail(f"min_depth_m ({fmt(self.min_depth_m)} m) must be less than max_depth_m ({fmt(self.max_depth_m)} m)",
                 "min_depth_m" if given else "max_depth_m")
        return self

    @model_validator(mode="before")
    @classmethod
    def _keys(cls, data: Any, info: ValidationInfo) -> Any:
        if isinstance(data, dict) and isinstance(info.context, dict):
            info.context["safety_keys"] = tuple(data)
        return data


@dataclass(frozen=True, config=CONFIG)
class LoggingConfig(Section):
    """``logging:`` — ``dir`` the run directories go under (relative to the working
    directory of the run) and ``tlog``: also record a MAVLink telemetry log."""

    dir: Annotated[str, string(nonempty=True)] = "runs"
    tlog: Flag = True


@dataclass(frozen=True, config=CONFIG)
class SimConfig(Section):
    """``sim:`` — the simulated world of dry runs (``connection.url: sitl``): ``seed`` of every
    random stream, start depth (m) and heading (rad, written ``initial_yaw_deg``), battery (V),
    floor depth (m, or None: open water), constant current (m/s, NED) and its Gauss-Markov
    sigma (m/s), depth noise sigma (m), ``vehicle`` (the simulator's own
    :class:`sitl.params.VehicleParams`, validated by it), and ``positioning`` (a DVL:
    LOCAL_POSITION_NED is sent only then)."""

    yaml_hints: ClassVar[dict[str, str]] = {"initial_yaw_rad": "write initial_yaw_deg (degrees)"}
    seed: Annotated[int, integer(0)] = 0
    initial_depth_m: Real = 0.2
    initial_yaw_rad: Real = math.radians(240.0)
    battery_v: BatteryVoltage = 14.8
    floor_depth_m: PositiveOrNone = None
    current_ned_mps: Vec3 = (0.0, 0.0, 0.0)
    current_sigma_mps: NonNegative = 0.0
    depth_noise_m: NonNegative = 0.001
    vehicle: VehicleParams = VehicleParams()
    positioning: Flag = True

    @field_validator("vehicle", mode="before")
    @classmethod
    def _vehicle(cls, value: Any) -> Any:
        if value is None:
            return {}
        if not isinstance(value, (dict, VehicleParams)):
            fail(f"expected a mapping of simulator vehicle parameters, got {show(value)}")
        return value

    @model_validator(mode="after")
    def _above_floor(self) -> Self:
        if self.floor_depth_m is not None and self.initial_depth_m > self.floor_depth_m:
            fail(f"{fmt(self.initial_depth_m)} m is below sim.floor_depth_m ({fmt(self.floor_depth_m)} m)",
                 "initial_depth_m")
        return self


