"""The profile's other sections and the whole :class:`Profile` (units and equations in each docstring)."""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path
from typing import Annotated, Any, Literal, Self, get_args

from pydantic import (
    AfterValidator,
    BeforeValidator,
    Field,
    ValidationInfo,
    field_validator,
    model_validator,
)
from pydantic.dataclasses import dataclass

from gcs.link.endpoint import Endpoint, parse_endpoint
from gcs.profile.models import (
    AXES,
    CHECK_DEFAULT,
    CONFIG,
    STRICT,
    ConstantRef,
    Flag,
    Gain,
    MoveRef,
    NonEmpty,
    NonNeg,
    PerAxis,
    Positive,
    PositiveInf,
    Real,
    Section,
    SinusoidRef,
    SysId,
    Text,
    TrajectoryConfig,
    Vec6,
    WaypointsRef,
    ctx,
    default,
    expect,
    fail,
    pick,
    remember,
    show,
)
from gcs.profile.simulated import SimConfig
from sitl.params import BatteryVoltage

ControllerType = Literal["pid", "asmc", "smcft"]
DepthSource = Literal["scaled_pressure2", "scaled_pressure", "global_position_int", "vfr_hud", "local_position_ned"]
CONTROLLER_TYPES: tuple[str, ...] = get_args(ControllerType)
MAX_LOOP_RATE_HZ = 100.0  # above this the MAVLink link cannot carry the commands (one MANUAL_CONTROL per tick)
MAX_FLEET = 32  # vehicles in one fleet section


@dataclass(frozen=True, config=CONFIG)
class ConnectionConfig(Section):
    """``connection:`` — ``url`` (``sitl``, ``udpin:HOST:PORT``, ``udpout:HOST:PORT``, ``tcp:HOST:PORT``,
    ``serial:PATH[:BAUD]``), our ``gcs_sysid`` 1..255 / ``gcs_compid`` 0..255, ``vehicle_sysid`` 1..255 or None
    (first submarine heartbeat), and ``heartbeat_timeout_s`` (s) to wait for the first heartbeat."""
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
    """``output:`` — ``mode`` (MANUAL_CONTROL or RC_CHANNELS_OVERRIDE messages), ``max_thrust_fraction``, a scale in
    (0, 1] on the axis commands, and ``battery_v``, the battery voltage (V) the allocation's T200 curve assumes (a
    real vehicle's may differ)."""
    mode: Literal["manual_control", "rc_override"] = "manual_control"
    max_thrust_fraction: Annotated[float, STRICT, Field(gt=0, le=1), expect("a number in (0, 1]")] = 1.0
    battery_v: BatteryVoltage = 14.8


def _carried(value: float) -> float:
    if value > MAX_LOOP_RATE_HZ:
        fail(f"expected a number in (0, {MAX_LOOP_RATE_HZ:g}], got {show(value)}: the link cannot carry more "
             f"than {MAX_LOOP_RATE_HZ:g} Hz of commands")
    return value


@dataclass(frozen=True, config=CONFIG)
class LoopConfig(Section):
    """``loop:`` — ``rate_hz``, the control rate, Hz, in (0, 100] (the paper ran at 10 Hz)."""
    rate_hz: Annotated[Positive, AfterValidator(_carried), remember("rate_hz"), CHECK_DEFAULT] = 10.0
    trigger: Literal["fixed", "sample"] = "fixed"  # sample: a step on each new ATTITUDE (watchdog: fixed)

    @property
    def period_s(self) -> float:
        """Nominal loop period, s."""
        return 1.0 / self.rate_hz


@dataclass(frozen=True, config=CONFIG)
class MissionConfig(Section):
    """``mission:`` — ``duration_s`` of the controlled run (s, > 0), ``arm`` before and ``disarm_at_end``, and the
    MAVLink message giving depth (``scaled_pressure2`` = the Bar30)."""
    duration_s: Annotated[Positive, remember("duration_s"), CHECK_DEFAULT] = 60.0
    arm: Flag = True
    disarm_at_end: Flag = True
    depth_source: DepthSource = "scaled_pressure2"
    ready_timeout_s: Positive = 30.0  # s to wait for the vehicle's EKF before refusing (gcs.runtime.readiness)


@dataclass(frozen=True, config=CONFIG)
class PIDGains(Section):
    """``controller.pid:`` — eq. 33, tau = -kp e - ki ∫e dt - kd e_dot; per-axis gains >= 0: N/m, N/(m s), N s/m on
    x, y, z and N·m/rad, N·m/(rad s), N·m s/rad on the angles."""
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
    """``controller.smc:`` — eq. 35-37, shared by the asymptotic SMC and SMC-FT: ``alpha`` (eq. 22, 1/s; asmc only),
    ``kappa`` (eq. 23, 1/s), ``ki`` (eq. 25, units of S per s), ``kd`` (eq. 26, N s/m or N·m s/rad), ``switching``
    sign (the paper) or sat with a ``boundary`` width phi in units of S (kept but unused with sign)."""
    ki: Gain
    kd: Annotated[Vec6, PerAxis(False, why="; K_d = 0 gives no output")]
    alpha: Annotated[Vec6, PerAxis(False)] | None = None
    kappa: Annotated[Vec6, PerAxis(True, fill=5.0)] = (5.0,) * 6
    switching: Literal["sign", "sat"] = "sign"
    boundary: Annotated[Vec6, PerAxis(True, fill=1.0)] | None = None

    @model_validator(mode="after")
    def _required(self, info: ValidationInfo) -> Self:
        if self.alpha is None and ctx(info).get("type") == "asmc":
            fail("required when controller.type is asmc (the constant alpha, eq. 36)", "alpha")
        if self.boundary is None and self.switching == "sat" and ctx(info).get("yaml"):
            fail("required when controller.smc.switching is sat", "boundary")
        return self


@dataclass(frozen=True, config=CONFIG)
class TBGConfig(Section):
    """``controller.tbg:`` — the time-base generator gain alpha(t), eq. 27-29 (NOTES 1): ``alpha0`` > 0 (1 + eps, 0
    < eps << 1), ``delta`` in (0, 1) (the paper: 0.001), and ``alpha_c``, the constant alpha after t_b, 1/s (the
    paper: 10 depth, 5 heading)."""
    alpha0: Annotated[float, STRICT, Field(gt=0, allow_inf_nan=False),
                      expect("a positive number (the paper uses 1 + eps, 0 < eps << 1, e.g. 1.005)")] = 1.005
    delta: Annotated[float, STRICT, Field(gt=0, lt=1), expect("a number in (0, 1)")] = 0.001
    alpha_c: Annotated[Vec6, PerAxis(False, needs=lambda c: c.get("type") == "smcft")] = \
        default(z=10.0, roll=10.0, yaw=5.0)


def _axes(value: Any, info: ValidationInfo) -> tuple[str, ...]:
    if not isinstance(value, (list, tuple)):
        fail(f"expected a list of axis names ({', '.join(AXES)}), got {show(value)}")
    if not value:
        fail("expected at least one axis")
    for i, name in enumerate(value):
        pick(name, AXES, i)
        if name in value[:i]:
            fail(f"axis {name} is listed twice", i)
        if name == "pitch":
            fail("pitch cannot be controlled: the vectored BlueROV2 frame has no pitch authority (ArduSub's pitch "
                 "factors are all 0)", i)
    axes = tuple(a for a in AXES if a in value)
    ctx(info)["axes"] = axes  # for the per-axis checks that follow
    return axes


@dataclass(frozen=True, config=CONFIG)  # not kw_only: pydantic would validate the defaults first
class ControllerConfig(Section):
    """``controller:`` — the law (pid, asmc, smcft), the DOF it drives (``axes``; the others get zero demand),
    ``t_b_s`` (SMC-FT convergence time t_b, s after the start; smcft only, >= two loop periods, <=
    mission.duration_s), ``tau_limit`` (per-axis clamp on tau, N or N·m, may be inf) and the gains."""
    type: Annotated[ControllerType, remember("type"), CHECK_DEFAULT]
    # first, and checked when defaulted too: the per-axis checks below read it
    axes: Annotated[tuple[str, ...], BeforeValidator(_axes), CHECK_DEFAULT] = ("z", "roll", "yaw")
    t_b_s: Positive | None = None
    tau_limit: Annotated[Vec6, PerAxis(True, fill=math.inf, allow_inf=True)] = default(z=80.0, roll=10.0, yaw=10.0)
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
                fail(f"{self.t_b_s:g} s is longer than mission.duration_s ({c['duration_s']:g} s)", "t_b_s")
            if "rate_hz" in c and self.t_b_s < 2.0 / c["rate_hz"]:
                fail(f"{self.t_b_s:g} s is shorter than two loop periods at loop.rate_hz = {c['rate_hz']:g} "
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


@dataclass(frozen=True, config=CONFIG)
class DifferentiatorConfig(Section):
    """``differentiator:`` — how e_dot is estimated: ``levant`` (eq. 38) with ``lambda1`` > 0, ``lambda2`` > 1 (1.5
    and 1.1 for L = 1, NOTES 9) scaled by L**0.5 and L, ``lipschitz`` L per axis (bound on |f''|, m/s^2 or rad/s^2);
    or ``euler`` (backward difference) with a first-order low-pass ``lowpass_tau_s`` (s). ``init``: first_sample or
    zero (the paper)."""
    type: Annotated[Literal["levant", "euler"], remember("dtype"), CHECK_DEFAULT] = "levant"
    lambda1: Positive = 1.5
    lambda2: Annotated[float, STRICT, Field(gt=1, allow_inf_nan=False),
                       expect("a number > 1 (j1 must outrun a signal whose derivative is L-Lipschitz)")] = 1.1
    lipschitz: Annotated[Vec6, PerAxis(True, fill=1.0, needs=lambda c: c.get("dtype") == "levant")] = \
        default(z=1.0, roll=5.0, yaw=5.0)
    init: Literal["first_sample", "zero"] = "first_sample"
    lowpass_tau_s: NonNeg = 0.0

    @model_validator(mode="after")
    def _euler_only(self) -> Self:
        if self.lowpass_tau_s > 0 and self.type != "euler":
            fail(f"only used by differentiator.type euler, not {self.type} (set it to 0)", "lowpass_tau_s")
        return self


@dataclass(frozen=True, config=CONFIG)
class EstimatorConfig(Section):
    """``estimator:`` — how the loop estimates depth, heave rate and heading rate. ``depth``: the differentiators of
    ``differentiator:`` (paper eq. 38, what the app always did) or kalman
    (:class:`gcs.control.estimators.DepthKalman`, the depth source fused with the IMU's vertical specific force);
    ``yaw_rate``: differentiator or gyro (ATTITUDE.yawspeed, rad/s); for the Kalman filter: ``imu``, the
    accelerometer message fused (none: a constant-velocity model), ``accel_noise`` (m/s^2, white-noise sigma of the
    vertical acceleration input per IMU sample: an assumption, ~10x a MEMS accelerometer's noise at 100 Hz to cover
    vibration and attitude error), ``accel_noise_no_imu`` (m/s^2, the spread of the unmodelled heave acceleration
    while no IMU sample comes: an assumption, ~2x the largest the thrusters give, 80 N / ~17 kg with added mass ~
    4.7 m/s^2), ``bias_walk`` (m/s^3, random walk of the accelerometer bias; 0 = no bias state), ``depth_noise_m``
    (m, sigma of one depth reading) and ``depth_delay_s`` (s, age of a depth reading when it is stamped; null = the
    source's default, :data:`gcs.control.estimators.DEFAULT_DELAY_S`)."""
    depth: Literal["differentiator", "kalman"] = "differentiator"
    yaw_rate: Literal["differentiator", "gyro"] = "differentiator"
    imu: Literal["none", "raw_imu", "scaled_imu2"] = "scaled_imu2"
    accel_noise: Positive = 0.5
    accel_noise_no_imu: Positive = 10.0
    bias_walk: NonNeg = 0.0
    depth_noise_m: Positive = 0.003
    depth_delay_s: Annotated[float | None, STRICT, Field(ge=0, le=1), expect("a number in [0, 1] or null")] = None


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
    # Hysteresis and stream rates (another station on the link may change them, see the
    # README "Alongside QGroundControl, MAVProxy and BlueOS"): a stale or slow source is
    # judged bad after ``stale_enter_periods`` control periods in a row and good again after
    # ``stale_leave_periods``; a source arriving below its minimum rate (Hz, measured over
    # 2 s on the vehicle's clock; 0 = not judged) holds its axes neutral, and stops the
    # mission if not restored within ``rate_restore_s``.
    stale_enter_periods: Annotated[int, STRICT, Field(ge=1, le=1000), expect("an integer in 1..1000")] = 2
    stale_leave_periods: Annotated[int, STRICT, Field(ge=1, le=1000), expect("an integer in 1..1000")] = 10
    min_attitude_rate_hz: NonNeg = 25.0
    min_depth_rate_hz: NonNeg = 20.0
    rate_restore_s: Positive = 3.0

    @model_validator(mode="after")
    def _ordered(self, info: ValidationInfo) -> Self:
        if self.min_depth_m >= self.max_depth_m:
            given = not ctx(info).get("yaml") or "min_depth_m" in ctx(info)["keys"]
            fail(f"min_depth_m ({self.min_depth_m:g} m) must be less than max_depth_m ({self.max_depth_m:g} m)",
                 "min_depth_m" if given else "max_depth_m")
        return self


@dataclass(frozen=True, config=CONFIG)
class LoggingConfig(Section):
    """``logging:`` — ``dir`` the run directories go under (relative to the working directory of the run) and
    ``tlog``: also record a MAVLink telemetry log."""
    dir: NonEmpty = "runs"
    tlog: Flag = True


def _name(name: str) -> str:
    if any(c in name for c in "/\\") or any(ord(c) < 32 for c in name):
        fail(f"expected a name without slashes or control characters, got {show(name)}")
    return name


def _fleet(value: Any) -> tuple[dict[str, Any], ...] | None:
    """The members' overrides, shape only (:func:`gcs.profile.parse_profile` validates each as a profile)."""
    if value is None:
        return value
    if not isinstance(value, (list, tuple)) or not value:
        fail(f"expected a non-empty list of per-vehicle overrides, got {show(value)}")
    if len(value) > MAX_FLEET:
        fail(f"at most {MAX_FLEET} vehicles, got {len(value)}")
    for i, member in enumerate(value):
        if not isinstance(member, dict):
            fail(f"expected a mapping of profile keys to override, got {show(member)}", i)
        if "fleet" in member:
            fail("a fleet member cannot have a fleet of its own", i, "fleet")
    return tuple(value)


@dataclass(frozen=True, kw_only=True, config=CONFIG)
class Profile(Section):
    """A whole validated mission profile: ``name`` defaults to the file's stem; ``fleet`` holds per-vehicle override
    mappings (:func:`gcs.profile.fleet_members`); ``source`` is where it was read from (not part of equality, not
    written out)."""
    # Field order is validation order: loop and mission before the controller (t_b_s needs
    # them), the controller before the sections that depend on its axes.
    name: Annotated[NonEmpty, AfterValidator(_name)]
    description: Text = ""
    connection: ConnectionConfig = ConnectionConfig()
    output: OutputConfig = OutputConfig()
    loop: LoopConfig = LoopConfig()
    mission: MissionConfig = MissionConfig()
    controller: ControllerConfig
    differentiator: DifferentiatorConfig = DifferentiatorConfig()
    estimator: EstimatorConfig = EstimatorConfig()
    trajectory: TrajectoryConfig
    safety: SafetyConfig = SafetyConfig()
    logging: LoggingConfig = LoggingConfig()
    sim: SimConfig = SimConfig()
    fleet: Annotated[tuple[dict[str, Any], ...] | None, BeforeValidator(_fleet)] = None
    source: str = dataclasses.field(default="<profile>", compare=False)

    @model_validator(mode="before")
    @classmethod
    def _implicit(cls, data: Any, info: ValidationInfo) -> Any:
        """YAML mode: the name defaults to the file's stem; the sections whose values other checks use are validated
        from {} when absent (an absent trajectory then reports every driven axis as lacking its reference)."""
        if not ctx(info).get("yaml") or not isinstance(data, dict):
            return data
        stem = Path(ctx(info).get("source", "")).stem.strip("<>")
        absent = dict.fromkeys(("loop", "mission", "differentiator", "trajectory"))  # validated from {}
        return {"name": stem or "profile", **absent, **data}

    @model_validator(mode="after")
    def _envelope(self) -> Self:
        """Depth references inside [min_depth_m, max_depth_m]; for a dry run, the start too."""
        lo, hi = self.safety.min_depth_m, self.safety.max_depth_m
        env = f"outside the safety envelope [{lo:g}, {hi:g}] m (safety.min_depth_m, safety.max_depth_m)"
        z = self.trajectory.z
        if isinstance(z, SinusoidRef):
            for extreme in (z.offset - z.amplitude, z.offset + z.amplitude):
                if not lo <= extreme <= hi:
                    fail(f"the sinusoid (offset {z.offset:g} m ± amplitude {z.amplitude:g} m) reaches "
                         f"{extreme:g} m, {env}", "trajectory", "z")
        if isinstance(z, ConstantRef) and not lo <= z.value <= hi:
            fail(f"depth {z.value:g} m is {env}", "trajectory", "z", "value")
        if isinstance(z, MoveRef) and not lo <= z.target <= hi:
            fail(f"depth {z.target:g} m is {env}", "trajectory", "z", "target")
        for i, (_, v) in enumerate(z.points if isinstance(z, WaypointsRef) else ()):
            if not lo <= v <= hi:
                fail(f"depth {v:g} m is {env}", "trajectory", "z", "points", i, 1)
        # The sim section only matters for dry runs; there, starting outside would stop the run at once.
        if self.connection.url == "sitl" and not lo <= self.sim.initial_depth_m <= hi:
            fail(f"{self.sim.initial_depth_m:g} m is {env} (dry run)", "sim", "initial_depth_m")
        return self
