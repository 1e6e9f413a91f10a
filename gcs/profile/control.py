"""The sections of the control chain: ``controller`` (the law, its axes, t_b, the clamp and the gains),
``differentiator`` and ``estimator``."""

from __future__ import annotations

import math
from typing import Annotated, Any, Literal, Self, get_args

from pydantic import BeforeValidator, Field, ValidationInfo, model_validator
from pydantic.dataclasses import dataclass

from gcs.profile.per_axis import Gain, PerAxis, default, resolve
from gcs.profile.types import (
    AXES,
    CONFIG,
    STRICT,
    Flag,
    NonNeg,
    Positive,
    PositiveInf,
    Section,
    Vec6,
    expect,
    fail,
    from_yaml,
    pick,
    show,
)

ControllerType = Literal["pid", "asmc", "smcft"]
CONTROLLER_TYPES: tuple[str, ...] = get_args(ControllerType)


@dataclass(frozen=True, config=CONFIG)
class PIDGains(Section):
    """Eq. 33, tau = -kp e - ki ∫e dt - kd e_dot: N/m, N/(m s), N s/m (angles: N·m/rad, ...)."""
    kp: Gain
    ki: Gain
    kd: Gain


@dataclass(frozen=True, config=CONFIG)
class SMCGains(Section):
    """Eq. 35-37 (asmc and smcft): alpha (eq. 22, 1/s; asmc), kappa (eq. 23, 1/s), ki (eq. 25, S per s), kd (eq. 26,
    N s/m or N·m s/rad), sign (the paper) or sat switching with a boundary width in units of S."""
    ki: Gain
    kd: Annotated[Vec6, PerAxis(False, why="; K_d = 0 gives no output")]
    alpha: Annotated[Vec6, PerAxis(False)] | None = None
    kappa: Annotated[Vec6, PerAxis(True, fill=5.0)] = (5.0,) * 6
    switching: Literal["sign", "sat"] = "sign"
    boundary: Annotated[Vec6, PerAxis(True, fill=1.0)] | None = None


@dataclass(frozen=True, config=CONFIG)
class TBGConfig(Section):
    """The time-base generator gain alpha(t), eq. 27-29 (NOTES 1); ``alpha_c``: alpha after t_b, 1/s."""
    alpha0: Annotated[float, STRICT, Field(gt=0, allow_inf_nan=False),
                      expect("a positive number (the paper uses 1 + eps, 0 < eps << 1, e.g. 1.005)")] = 1.005
    delta: Annotated[float, STRICT, Field(gt=0, lt=1), expect("a number in (0, 1)")] = 0.001
    alpha_c: Annotated[Vec6, PerAxis(False)] = default(z=10.0, roll=10.0, yaw=5.0)  # needed by smcft only


def _axes(value: Any) -> tuple[str, ...]:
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
    return tuple(a for a in AXES if a in value)


@dataclass(frozen=True, config=CONFIG)  # not kw_only: pydantic would validate the defaults first
class ControllerConfig(Section):
    """``controller:`` — the law, the DOF it drives (the others get zero demand), SMC-FT's convergence time t_b (s
    after the start), the clamp on tau (N or N·m) and the gains."""
    type: ControllerType
    axes: Annotated[tuple[str, ...], BeforeValidator(_axes)] = ("z", "roll", "yaw")
    t_b_s: Positive | None = None
    tau_limit: Annotated[Vec6, PerAxis(True, fill=math.inf, allow_inf=True)] = default(z=80.0, roll=10.0, yaw=10.0)
    pid: PIDGains | None = None
    smc: SMCGains | None = None
    tbg: TBGConfig = TBGConfig()
    # smcft: a new depth or heading target's move along the sliding surface is fed forward on the nominal plant
    # (gcs.runtime.control_stage); false: the law alone, as the paper flies it
    target_feedforward: Flag = True

    @model_validator(mode="after")
    def _consistent(self, info: ValidationInfo) -> Self:
        if from_yaml(info):
            self._gains_for_axes()
        if self.type == "smcft":
            if self.t_b_s is None:
                fail("required when controller.type is smcft (the convergence time t_b, s)", "t_b_s")
        elif self.t_b_s is not None:
            fail(f"only used by controller.type smcft, not {self.type} (remove it or set it to null)", "t_b_s")
        if self.pid is None and self.type == "pid":
            fail("required when controller.type is pid (kp, ki, kd)", "pid")
        if self.smc is None and self.type != "pid":
            fail(f"required when controller.type is {self.type} (kappa, ki, kd, ...)", "smc")
        return self

    def _gains_for_axes(self) -> None:
        """The per-axis values against :attr:`axes` (YAML input: Python values are taken as given)."""
        resolve(self, self.axes, ())
        if self.pid is not None:
            resolve(self.pid, self.axes, ("pid",))
            for a in self.axes:
                i = AXES.index(a)
                if self.pid.kp[i] == self.pid.ki[i] == self.pid.kd[i] == 0:
                    fail(f"kp, ki and kd are all 0 on controlled axis {a}: it would get no demand", "pid")
        if self.smc is not None:
            resolve(self.smc, self.axes, ("smc",))
            if self.smc.alpha is None and self.type == "asmc":
                fail("required when controller.type is asmc (the constant alpha, eq. 36)", "smc", "alpha")
            if self.smc.boundary is None and self.smc.switching == "sat":
                fail("required when controller.smc.switching is sat", "smc", "boundary")
        resolve(self.tbg, self.axes, ("tbg",), needs={"alpha_c": self.type == "smcft"})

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
    """``differentiator:`` — e_dot by levant (eq. 38; lambdas for L = 1, NOTES 9, scaled by L**0.5 and L; L bounds
    |f''|, m/s^2 or rad/s^2) or euler (backward difference, then a first-order low-pass, s)."""
    type: Literal["levant", "euler"] = "levant"
    lambda1: Positive = 1.5
    lambda2: Annotated[float, STRICT, Field(gt=1, allow_inf_nan=False),
                       expect("a number > 1 (j1 must outrun a signal whose derivative is L-Lipschitz)")] = 1.1
    lipschitz: Annotated[Vec6, PerAxis(True, fill=1.0)] = default(z=1.0, roll=5.0, yaw=5.0)  # needed by levant
    init: Literal["first_sample", "zero"] = "first_sample"
    lowpass_tau_s: NonNeg = 0.0

    @model_validator(mode="after")
    def _euler_only(self) -> Self:
        if self.lowpass_tau_s > 0 and self.type != "euler":
            fail(f"only used by differentiator.type euler, not {self.type} (set it to 0)", "lowpass_tau_s")
        return self


@dataclass(frozen=True, config=CONFIG)
class DepthHealthConfig(Section):
    """``estimator.health:`` — the depth readings' innovation monitor (:mod:`gcs.control.depth_health`): a reading
    ``spike_sigma`` sigma off the prediction is not used, ``spike_run`` in a row or an innovation RMS over ``window``
    readings above ``noisy_ratio`` times the modelled sigma holds heave neutral (.inf = off)."""
    window: Annotated[int, STRICT, Field(ge=2, le=1000), expect("an integer in 2..1000")] = 20
    noisy_ratio: PositiveInf = 4.0
    spike_sigma: PositiveInf = 8.0
    spike_run: Annotated[int, STRICT, Field(ge=1, le=100), expect("an integer in 1..100")] = 3


@dataclass(frozen=True, config=CONFIG)
class EstimatorConfig(Section):
    """``estimator:`` — depth and heave rate by the differentiators (eq. 38) or
    :class:`gcs.control.estimators.DepthKalman` (depth fused with the IMU's vertical specific force; imu none: a
    constant-velocity model); heading rate differentiated or ATTITUDE.yawspeed (rad/s)."""
    depth: Literal["differentiator", "kalman"] = "differentiator"
    yaw_rate: Literal["differentiator", "gyro"] = "differentiator"
    imu: Literal["none", "raw_imu", "scaled_imu2"] = "scaled_imu2"
    accel_noise: Positive = 0.5  # m/s^2 per IMU sample: assumed, ~10x a MEMS accelerometer's (vibration, attitude)
    accel_noise_no_imu: Positive = 10.0  # m/s^2 without IMU samples: ~2x the thrusters' 80 N / ~17 kg (added mass)
    bias_walk: NonNeg = 0.0  # m/s^3, random walk of the accelerometer bias; 0 = no bias state
    depth_noise_m: Positive = 0.003  # sigma of one depth reading
    depth_delay_s: Annotated[float | None, STRICT, Field(ge=0, le=1), expect("a number in [0, 1] or null")] = None
    # age of a depth reading when stamped; null: the source's (gcs.control.estimators.DEFAULT_DELAY_S)
    health: DepthHealthConfig = DepthHealthConfig()


