"""The one factory: a validated :class:`gcs.profile.Profile` -> the stages one mission runs.

:func:`build_plan` turns the profile into the profile-bound stages (estimator, reference,
controller, allocator) and the mission's settings; :func:`build_stages` adds the two that
need the connection (telemetry from the vehicle, the output) and the supervisor.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
import numpy.typing as npt

from gcs.control import (
    DOF,
    PID,
    YAW,
    Allocator,
    Constant,
    Controller,
    EulerDifferentiator,
    LevantDifferentiator,
    Reference6,
    Sinusoid,
    SlidingModeController,
    SmoothMove,
    T200Curve,
    TBGGain,
    Trajectory,
    Unwrapper,
    Waypoints,
    Z,
    wrap_pi,
)
from gcs.control.depth_health import DepthHealth
from gcs.control.estimators import DEFAULT_DELAY_S, DepthKalman
from gcs.control.feasibility import WU2018_HEAVE, WU2018_YAW, AxisModel
from gcs.control.plane import Circle, Lawnmower, PathHeading, PlaneAxis, PlanePath
from gcs.link.codec import mavlink
from gcs.output import Output
from gcs.pilot import PilotSource
from gcs.pilot.axes import PASS_THROUGH, axis_capacity
from gcs.profile import AlongPathRef, CircleRef, ConstantRef, HoldRef, MoveRef, SinusoidRef, WaypointsRef
from gcs.runtime.control_stage import ControllerStage
from gcs.runtime.pilot_stage import PilotStage
from gcs.runtime.stages import (
    AllocatorStage,
    DepthFilter,
    Differentiator,
    Estimator,
    OutputStage,
    ReferenceStage,
    SupervisorStage,
    Telemetry,
)
from gcs.runtime.thrust_voltage import ThrustVoltage
from gcs.safety import Supervisor
from gcs.vehicle import Vehicle

if TYPE_CHECKING:  # annotations only
    from gcs.profile import (
        ControllerConfig,
        DifferentiatorConfig,
        EstimatorConfig,
        LawnmowerRef,
        Profile,
        SafetyConfig,
    )

Vec = npt.NDArray[np.float64]

DEPTH_MSG_IDS = {
    "scaled_pressure2": mavlink.MAVLINK_MSG_ID_SCALED_PRESSURE2,
    "scaled_pressure": mavlink.MAVLINK_MSG_ID_SCALED_PRESSURE,
    "global_position_int": mavlink.MAVLINK_MSG_ID_GLOBAL_POSITION_INT,
    "vfr_hud": mavlink.MAVLINK_MSG_ID_VFR_HUD,
    "local_position_ned": mavlink.MAVLINK_MSG_ID_LOCAL_POSITION_NED,
}
IMU_MSG_IDS = {"raw_imu": mavlink.MAVLINK_MSG_ID_RAW_IMU, "scaled_imu2": mavlink.MAVLINK_MSG_ID_SCALED_IMU2}
#: Hz asked for the IMU message the depth filter fuses (ArduSub streams it at up to ~100 Hz)
IMU_RATE_HZ = 100.0
#: Hz asked for the depth source (and LOCAL_POSITION_NED when x/y are flown)
DEPTH_RATE_HZ = 50.0


def stream_rates_hz(rate_hz: float, trigger: str, depth_msg_id: int, position: bool,
                    imu_msg_id: int | None) -> dict[int, float]:
    """Message id -> Hz a mission asks the vehicle for (:meth:`Session.assert_streams` sends
    them in this order; the pre-dive check probes the same table). ATTITUDE is asked faster
    than a fixed-schedule loop (a sample then waits at most a fraction of a period on the
    vehicle before it is sent) and at the loop's rate when each ATTITUDE triggers a step;
    ``position``: LOCAL_POSITION_NED for x/y; ``imu_msg_id``: the depth filter's IMU."""
    wanted = {
        mavlink.MAVLINK_MSG_ID_ATTITUDE: rate_hz if trigger == "sample" else min(200.0, max(2.0 * rate_hz, 50.0)),
        depth_msg_id: DEPTH_RATE_HZ,
        mavlink.MAVLINK_MSG_ID_SERVO_OUTPUT_RAW: min(rate_hz, 10.0),
        mavlink.MAVLINK_MSG_ID_SYS_STATUS: 2.0,
    }
    if position:
        wanted[mavlink.MAVLINK_MSG_ID_LOCAL_POSITION_NED] = DEPTH_RATE_HZ
    if imu_msg_id is not None:
        wanted[imu_msg_id] = IMU_RATE_HZ
    return wanted


@dataclass(frozen=True)
class Plan:
    """Everything a mission needs, built once from the profile. Never reassigned: the
    stages it holds carry the state (the current t_b is :attr:`control`'s)."""

    profile: Profile
    rate_hz: float
    duration_s: float
    controller_type: str
    axis_mask: npt.NDArray[np.bool_]
    #: the reference stage: built at the first measurement, or from ``initial_eta`` if given
    anchor: ReferenceStage
    estimator: Estimator
    control: ControllerStage
    allocation: AllocatorStage
    allocator: Allocator
    voltage: ThrustVoltage  #: the battery voltage the allocator's curve follows (output.thrust_voltage)
    safety: SafetyConfig
    depth_source: str
    depth_msg_id: int
    arm: bool
    disarm_at_end: bool
    connect_timeout_s: float
    arm_retry_s: float = 8.0
    default_pilot_gain: float = 0.5
    imu_source: str | None = None  #: the IMU message the depth filter fuses, None for none
    trigger: str = "fixed"  #: loop.trigger: "fixed" schedule or "sample" (each new ATTITUDE)
    ready_timeout_s: float = 30.0  #: s to wait for the vehicle's EKF before refusing

    @property
    def streams(self) -> dict[int, float]:
        """Message id -> Hz the mission asks the vehicle for (:func:`stream_rates_hz`)."""
        return stream_rates_hz(self.rate_hz, self.trigger, self.depth_msg_id, self.uses_xy,
                               IMU_MSG_IDS[self.imu_source] if self.imu_source else None)

    @property
    def uses_xy(self) -> bool:
        """Whether x or y is flown (then a position source is required)."""
        return bool(self.axis_mask[0] or self.axis_mask[1])

    @property
    def controller(self) -> Controller:
        return self.control.controller

    @property
    def tb_s(self) -> float | None:
        """The current SMC-FT convergence time after t0 (s); a restart may change it."""
        return self.control.tb_s


def build_controller(c: ControllerConfig, tb_s: float | None = None) -> PID | SlidingModeController:
    """The controller of a profile's ``controller`` section (t_b may be overridden)."""
    if c.type == "pid":
        if c.pid is None:
            raise ValueError("controller.type pid needs controller.pid")
        return PID(c.pid.kp, c.pid.ki, c.pid.kd, tau_limit=c.tau_limit)
    smc = c.smc
    if smc is None:
        raise ValueError(f"controller.type {c.type} needs controller.smc")
    phi = smc.boundary if smc.switching == "sat" else None
    if c.type == "asmc":
        return SlidingModeController(smc.alpha, kappa=smc.kappa, k_i=smc.ki, k_d=smc.kd, tau_limit=c.tau_limit,
                                     switching=smc.switching, phi=phi)
    # as arrays: TBGGain broadcasts them per axis
    gain = TBGGain(alpha0=np.asarray(c.tbg.alpha0), delta=np.asarray(c.tbg.delta), alpha_c=np.asarray(c.tbg.alpha_c))
    return SlidingModeController(tbg_gain=gain, tb_s=tb_s if tb_s is not None else c.t_b_s, kappa=smc.kappa,
                                 k_i=smc.ki, k_d=smc.kd, tau_limit=c.tau_limit, switching=smc.switching, phi=phi)


def build_trajectory(axis: str, spec: ConstantRef | HoldRef | SinusoidRef | MoveRef | WaypointsRef,
                     initial: float) -> Trajectory:
    """One axis' trajectory; ``initial`` (m or rad) is where a ``move`` starts from and what
    a ``hold`` holds (NaN until the axis is measured: the reference stage rebuilds it then).

    On an angle axis a move takes the short way round: it starts at the angle equal to
    ``initial`` (mod 2 pi) nearest the target.
    """
    if isinstance(spec, ConstantRef):
        return Constant(spec.value)
    if isinstance(spec, HoldRef):
        return Constant(initial)
    if isinstance(spec, SinusoidRef):
        return Sinusoid(spec.offset, spec.amplitude, spec.period_s, phase_rad=spec.phase_rad)
    if isinstance(spec, MoveRef):
        if DOF.index(axis) >= 3 and math.isfinite(initial):
            initial = spec.target + float(wrap_pi(initial - spec.target))
        return SmoothMove(initial, spec.target, 0.0, spec.duration_s)
    if isinstance(spec, WaypointsRef):
        return Waypoints(spec.points)
    raise ValueError(f"unknown trajectory type {spec.kind!r} for {axis}")


def build_differentiator(d: DifferentiatorConfig, n: int, lipschitz: Vec) -> Differentiator:
    """The profile's differentiator for an ``n``-vector with the given Lipschitz bounds."""
    if d.type == "euler":
        return EulerDifferentiator(n=n, tau_lp_s=d.lowpass_tau_s)
    return LevantDifferentiator(n=n, lambda1=d.lambda1, lambda2=d.lambda2, lipschitz=lipschitz, init=d.init)


def build_plane(ref: CircleRef | LawnmowerRef | None) -> PlanePath | None:
    """A profile's ``trajectory.plane`` as a control-core path (None when absent)."""
    if ref is None:
        return None
    if isinstance(ref, CircleRef):
        return Circle(ref.center[0], ref.center[1], ref.radius, ref.period_s, ref.clockwise, ref.start_rad)
    return Lawnmower(ref.origin[0], ref.origin[1], ref.length, ref.spacing, ref.legs, ref.speed_mps, ref.turn_s)


def build_reference(profile: Profile, initial_eta: Vec) -> Reference6:
    """The profile's trajectories; ``initial_eta`` (6,) is the pose a ``move`` starts from."""
    trajectories: dict[int | str, Trajectory] = {}
    plane = build_plane(profile.trajectory.plane)
    if plane is not None:
        trajectories["x"], trajectories["y"] = PlaneAxis(plane, 0), PlaneAxis(plane, 1)
    for i, axis in enumerate(DOF):
        spec = getattr(profile.trajectory, axis)
        if isinstance(spec, AlongPathRef):
            assert plane is not None, "the profile refuses along_path without trajectory.plane"
            trajectories[axis] = PathHeading(plane, spec.offset_rad)
        elif spec is not None:
            trajectories[axis] = build_trajectory(axis, spec, float(initial_eta[i]))
    return Reference6(trajectories)


def build_estimator(profile: Profile) -> Estimator:
    """The estimator stage: the differentiators (paper eq. 38), with the depth filter and the
    gyro heading rate when ``estimator:`` asks for them."""
    d = profile.differentiator
    lip = np.asarray(d.lipschitz, dtype=float)
    e: EstimatorConfig = profile.estimator
    depth_filter = None
    if e.depth == "kalman":
        delay = e.depth_delay_s if e.depth_delay_s is not None else DEFAULT_DELAY_S[profile.mission.depth_source]
        kalman = DepthKalman(accel_noise=e.accel_noise, depth_noise_m=e.depth_noise_m, bias_walk=e.bias_walk,
                             history_s=max(1.0, 4.0 * delay))
        depth_filter = DepthFilter(kalman, delay, e.accel_noise_no_imu)
    h = e.health
    return Estimator(build_differentiator(d, 1, lip[2:3]), build_differentiator(d, 3, lip[3:6]),
                     build_differentiator(d, 2, lip[0:2]), Unwrapper(), depth_filter, e.yaw_rate == "gyro",
                     DepthHealth(h.window, h.noisy_ratio, h.spike_sigma, h.spike_run), e.depth_noise_m)


#: the nominal plant of a move's feed-forward and of the pilot's (the vehicle's measured yaw replaces Wu's)
NOMINAL_MODELS = {Z: WU2018_HEAVE, YAW: WU2018_YAW}


def build_control_stage(c: ControllerConfig, tb_s: float | None) -> ControllerStage:
    """The law of ``c`` at ``tb_s`` (SMC-FT), and, with ``c.target_feedforward``, its moves to a new depth or
    heading fed forward on the nominal plant (:mod:`gcs.runtime.control_stage`)."""
    models = NOMINAL_MODELS if c.type == "smcft" and c.target_feedforward else {}
    return ControllerStage(build_controller(c, tb_s), tb_s, {i: m for i, m in models.items() if c.active[i]},
                           c.tau_limit, c.tbg.alpha0, c.tbg.delta)


def build_plan(profile: Profile, initial_eta: npt.ArrayLike | None = None, tb_s: float | None = None) -> Plan:
    """The mission's plan. ``initial_eta`` (6,): the pose a ``move`` starts from; by default
    the reference is anchored at the first measurement of the mission."""
    c = profile.controller
    given = None if initial_eta is None else build_reference(profile, np.asarray(initial_eta, dtype=float))
    mask = np.zeros(6, dtype=bool)
    for axis in c.axes:
        mask[DOF.index(axis)] = True
    out = profile.output
    # the start (and fallback): the profile's voltage; thrust_voltage: reported moves it to the vehicle's
    allocator = Allocator(curve=T200Curve.at_voltage(out.battery_v), max_coef=out.max_thrust_fraction)
    m = profile.mission
    tb = tb_s if tb_s is not None else (c.t_b_s if c.type == "smcft" else None)
    estimator = build_estimator(profile)
    e = profile.estimator

    def anchored(eta: Vec) -> Reference6:
        return build_reference(profile, eta)

    return Plan(
        profile=profile,
        rate_hz=profile.loop.rate_hz,
        duration_s=m.duration_s,
        controller_type=c.type,
        axis_mask=mask,
        anchor=ReferenceStage(anchored, mask, given),
        estimator=estimator,
        control=build_control_stage(c, tb),
        allocation=AllocatorStage(allocator),
        allocator=allocator,
        voltage=ThrustVoltage(allocator, out.battery_v, follow=out.thrust_voltage == "reported"),
        safety=profile.safety,
        depth_source=m.depth_source,
        depth_msg_id=DEPTH_MSG_IDS[m.depth_source],
        arm=m.arm,
        disarm_at_end=m.disarm_at_end,
        connect_timeout_s=profile.connection.heartbeat_timeout_s,
        imu_source=e.imu if e.depth == "kalman" and e.imu != "none" else None,
        trigger=profile.loop.trigger,
        ready_timeout_s=m.ready_timeout_s,
    )


@dataclass(frozen=True)
class Stages:
    """The stages of one mission, in data-flow order."""

    telemetry: Telemetry
    estimator: Estimator
    reference: ReferenceStage
    controller: ControllerStage
    supervisor: SupervisorStage
    allocator: AllocatorStage
    output: OutputStage
    voltage: ThrustVoltage  #: after the command: the battery voltage the next step's curve is at
    pilot: PilotStage | None = None  #: the pilot's sticks between the reference and the controller, if any


def build_pilot(plan: Plan, source: PilotSource, yaw_model: AxisModel | None = None) -> PilotStage:
    """The pilot stage on ``source``: full stick is the frame's capacity on a pass-through axis
    (:func:`gcs.pilot.axes.axis_capacity`, at the allocator's curve when built) and the
    smaller of that and ``controller.tau_limit`` on heave and yaw. The feed-forward's plant:
    ``yaw_model`` (the vehicle's measured fit) or Wu (2018)'s yaw, Wu's heave."""
    a, c = plan.allocator, plan.profile.controller
    rows = np.linalg.pinv(a.B).tolist()  # the allocator's least-squares forces per unit wrench
    cap = [axis_capacity(rows, i, a.max_forward_n, a.max_reverse_n) for i in range(6)]
    limits = [cap[i] if i in PASS_THROUGH else min(cap[i], c.tau_limit[i]) for i in range(6)]
    s = plan.safety
    models = {**NOMINAL_MODELS, YAW: yaw_model or WU2018_YAW}
    return PilotStage(source, plan.profile.pilot, plan.axis_mask.tolist(), limits, (s.min_depth_m, s.max_depth_m),
                      models, 1.0 / plan.rate_hz)


def build_stages(plan: Plan, vehicle: Vehicle, output: Output, pilot: PilotSource | None = None) -> Stages:
    """The plan's stages plus telemetry from ``vehicle``, the supervisor and ``output`` (and
    the pilot stage on ``pilot``, if given)."""
    return Stages(
        telemetry=Telemetry(vehicle, plan.depth_source, plan.uses_xy, plan.imu_source),
        estimator=plan.estimator,
        reference=plan.anchor,
        controller=plan.control,
        supervisor=SupervisorStage(Supervisor(plan.safety), plan.axis_mask, 1.0 / plan.rate_hz),
        allocator=plan.allocation,
        output=OutputStage(output, plan.allocator),
        voltage=plan.voltage,
        pilot=None if pilot is None else build_pilot(plan, pilot),
    )
