"""Turn a validated :class:`gcs.profile.Profile` into the objects one mission runs with."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from gcs.control import (
    Allocator,
    Constant,
    EulerDifferentiator,
    LevantDifferentiator,
    PID,
    Reference6,
    Sinusoid,
    SlidingModeController,
    SmoothMove,
    T200Curve,
    TBGGain,
    Unwrapper,
    Waypoints,
)
from gcs.control.plane import Circle, Lawnmower, PathHeading, PlaneAxis
from gcs.link.codec import mavlink
from gcs.safety import SafetyLimits

AXES = ("x", "y", "z", "roll", "pitch", "yaw")

DEPTH_MSG_IDS = {
    "scaled_pressure2": mavlink.MAVLINK_MSG_ID_SCALED_PRESSURE2,
    "scaled_pressure": mavlink.MAVLINK_MSG_ID_SCALED_PRESSURE,
    "global_position_int": mavlink.MAVLINK_MSG_ID_GLOBAL_POSITION_INT,
    "vfr_hud": mavlink.MAVLINK_MSG_ID_VFR_HUD,
    "local_position_ned": mavlink.MAVLINK_MSG_ID_LOCAL_POSITION_NED,
}


@dataclass
class Plan:
    """Everything a mission needs, built once from the profile (mutable: t_b can change)."""

    profile: object
    rate_hz: float
    duration_s: float
    controller: object
    controller_type: str
    tb_s: float | None
    axis_mask: np.ndarray
    reference: Reference6
    diff_depth: object
    diff_att: object
    diff_pos: object
    yaw_unwrapper: Unwrapper
    allocator: Allocator
    curve: T200Curve
    safety: SafetyLimits
    depth_source: str
    depth_msg_id: int
    arm: bool
    disarm_at_end: bool
    connect_timeout_s: float
    arm_retry_s: float = 8.0

    @property
    def uses_xy(self) -> bool:
        """Whether x or y is flown (then a position source is required)."""
        return bool(self.axis_mask[0] or self.axis_mask[1])
    default_pilot_gain: float = 0.5


def build_controller(c, tb_s: float | None = None):  # noqa: ANN001, ANN201
    """The controller of a profile's ``controller`` section (t_b may be overridden)."""
    if c.type == "pid":
        return PID(c.pid.kp, c.pid.ki, c.pid.kd, tau_limit=c.tau_limit)
    smc = c.smc
    kw = dict(kappa=smc.kappa, k_i=smc.ki, k_d=smc.kd, tau_limit=c.tau_limit, switching=smc.switching)
    if smc.switching == "sat":
        kw["phi"] = smc.boundary
    if c.type == "asmc":
        return SlidingModeController(smc.alpha, **kw)
    gain = TBGGain(alpha0=c.tbg.alpha0, delta=c.tbg.delta, alpha_c=c.tbg.alpha_c)
    return SlidingModeController(tbg_gain=gain, tb_s=tb_s if tb_s is not None else c.t_b_s, **kw)


def build_trajectory(axis: str, spec, initial: float):  # noqa: ANN001, ANN201
    """One axis' trajectory; ``initial`` (m or rad) is where a ``move`` starts from."""
    kind = spec.kind
    if kind == "constant":
        return Constant(spec.value)
    if kind == "sinusoid":
        return Sinusoid(spec.offset, spec.amplitude, spec.period_s, phase_rad=spec.phase_rad)
    if kind == "move":
        return SmoothMove(initial, spec.target, 0.0, spec.duration_s)
    if kind == "waypoints":
        return Waypoints(spec.points)
    raise ValueError(f"unknown trajectory type {kind!r} for {axis}")


def build_differentiator(d, n: int, lipschitz):  # noqa: ANN001, ANN201
    if d.type == "euler":
        return EulerDifferentiator(n=n, tau_lp_s=d.lowpass_tau_s)
    return LevantDifferentiator(n=n, lambda1=d.lambda1, lambda2=d.lambda2, lipschitz=lipschitz, init=d.init)


def build_plane(ref):  # noqa: ANN001, ANN201
    """A profile's ``trajectory.plane`` as a control-core path (None when absent)."""
    if ref is None:
        return None
    if ref.kind == "circle":
        return Circle(ref.center[0], ref.center[1], ref.radius, ref.period_s, ref.clockwise, ref.start_rad)
    return Lawnmower(ref.origin[0], ref.origin[1], ref.length, ref.spacing, ref.legs, ref.speed_mps, ref.turn_s)


def build_plan(profile, initial_eta=None, tb_s: float | None = None) -> Plan:  # noqa: ANN001
    """``initial_eta`` (6,) is the measured pose at the start (for ``move`` trajectories)."""
    c = profile.controller
    eta0 = np.zeros(6) if initial_eta is None else np.asarray(initial_eta, dtype=float)
    trajectories = {}
    plane = build_plane(profile.trajectory.plane)
    if plane is not None:
        trajectories["x"], trajectories["y"] = PlaneAxis(plane, 0), PlaneAxis(plane, 1)
    for i, axis in enumerate(AXES):
        spec = getattr(profile.trajectory, axis)
        if spec is not None and spec.kind == "along_path":
            trajectories[axis] = PathHeading(plane, spec.offset_rad)
        elif spec is not None:
            trajectories[axis] = build_trajectory(axis, spec, float(eta0[i]))
    mask = np.zeros(6, dtype=bool)
    for axis in c.axes:
        mask[AXES.index(axis)] = True
    d = profile.differentiator
    lip = np.asarray(d.lipschitz, dtype=float)
    curve = T200Curve.at_voltage(profile.sim.battery_v)
    s = profile.safety
    m = profile.mission
    tb = tb_s if tb_s is not None else (c.t_b_s if c.type == "smcft" else None)
    return Plan(
        profile=profile,
        rate_hz=profile.loop.rate_hz,
        duration_s=m.duration_s,
        controller=build_controller(c, tb),
        controller_type=c.type,
        tb_s=tb,
        axis_mask=mask,
        reference=Reference6(trajectories),
        diff_depth=build_differentiator(d, 1, [lip[2]]),
        diff_att=build_differentiator(d, 3, lip[3:6]),
        diff_pos=build_differentiator(d, 2, lip[0:2]),
        yaw_unwrapper=Unwrapper(),
        allocator=Allocator(curve=curve, max_coef=profile.output.max_thrust_fraction),
        curve=curve,
        safety=SafetyLimits(
            heartbeat_timeout_s=s.heartbeat_timeout_s,
            depth_stale_s=s.depth_stale_s,
            attitude_stale_s=s.attitude_stale_s,
            depth_frozen_s=s.depth_frozen_s,
            max_latency_s=s.max_latency_s,
            min_depth_m=s.min_depth_m,
            max_depth_m=s.max_depth_m,
        ),
        depth_source=m.depth_source,
        depth_msg_id=DEPTH_MSG_IDS[m.depth_source],
        arm=m.arm,
        disarm_at_end=m.disarm_at_end,
        connect_timeout_s=profile.connection.heartbeat_timeout_s,
    )

