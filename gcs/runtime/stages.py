"""The control loop's stages, in data-flow order, each a small object with one job.

    telemetry -> estimator -> reference -> controller -> supervisor -> allocator -> output

:class:`Telemetry` (:mod:`gcs.runtime.telemetry`) reads the newest samples from the vehicle
facade; :class:`Estimator` turns them into the pose ``eta`` and its rate ``eta_dot`` (the
differentiators, paper eq. 38, the repeated-reading hold and the yaw unwrapper);
:class:`ReferenceStage` gives ``eta_d`` (eq. 31-32), anchored at the first measurement, and
the tracking error;
:class:`~gcs.runtime.control_stage.ControllerStage` runs the control law (eq. 22-29, 33)
and owns its (re)start, the current t_b and a new set point's feed-forward;
:class:`SupervisorStage` masks what may not be commanded now;
:class:`AllocatorStage` maps the earth-frame demand to thruster coefficients (eq. 8-17,
30); :class:`OutputStage` sends them (or neutral). All are built by
:func:`gcs.runtime.build.build_plan` / :func:`~gcs.runtime.build.build_stages`.

Units: SI (m, rad, s, N, N·m, W); six values per vector in the DOF order of :mod:`gcs.control`:
lists of floats between the stages (see :class:`Estimate`), arrays in the step record.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Protocol

import numpy as np
import numpy.typing as npt

from gcs.control import (
    PITCH,
    ROLL,
    YAW,
    Allocator,
    Constant,
    Reference6,
    SmoothMove,
    Unwrapper,
    X,
    Y,
    Z,
    angle_error,
)
from gcs.control.allocation import axis_commands
from gcs.control.depth_health import DepthHealth, line_innovation
from gcs.control.estimators import DepthState
from gcs.control.kinematics import body_wrench
from gcs.output import Output
from gcs.runtime.depth_stage import DepthFilter, euler_yaw_rate
from gcs.runtime.telemetry import Measurement, Telemetry
from gcs.safety import Decision, Supervisor
from gcs.vehicle import Sample

__all__ = ["Differentiator", "Measurement", "Telemetry", "Estimate", "DepthFilter", "euler_yaw_rate", "Estimator",
           "Tracking", "ReferenceStage", "Verdict", "SupervisorStage", "Command",
           "AllocatorStage", "Sent", "OutputStage"]

Vec = npt.NDArray[np.float64]
BoolVec = npt.NDArray[np.bool_]
ANGLES = (ROLL, PITCH, YAW)


class Differentiator(Protocol):
    """A differentiator of an n-vector signal (Euler or Levant, :mod:`gcs.control.differentiators`)."""

    def update(self, t: float, f: Sequence[float]) -> list[float]:
        """Feed the sample ``f`` taken at ``t`` (s); return the derivative (per s) as floats,
        not to be modified."""
        ...


# -- estimator ------------------------------------------------------------------------------
@dataclass(frozen=True, slots=True)
class Estimate:
    """The estimator's output. The stages between the telemetry and the output pass plain
    lists of six floats (each stage's own; nobody writes to them): on the command's path
    numpy's per-call cost, run after 20 ms idle, is several times the arithmetic on six
    values; the step record's arrays are built after the command is written."""

    eta: list[float]  #: measured pose (m, rad), 0 where never measured
    eta_dot: list[float]  #: rates (m/s, rad/s) from the differentiators
    measured: BoolVec  #: the axes measured at least once
    newest_rx_s: float  #: receive time of the newest depth/attitude sample used (clock s), -inf before any
    depth: DepthState | None = None  #: the depth filter's state (``estimator.depth: kalman``), else None
    depth_fault: str | None = None  #: the depth monitor's fault (:mod:`gcs.control.depth_health`), held


class Estimator:
    """Pose and rates from new samples: each sample feeds its differentiator once.

    A stream faster than its sensor repeats the last reading (the Bar30 gives ~10 Hz):
    feeding repeats as new samples would make a staircase of the signal and of its
    derivative, so a repeated depth counts as new only :attr:`REPEAT_HOLD_S` after the last
    one fed (a vehicle that holds still still gets updates). Yaw is unwrapped before its
    differentiator, so a crossing of +-180 deg is no jump.

    Each new depth reading's innovation goes to ``health`` (:class:`DepthHealth`) first: a
    spike is not fed, a fault is :attr:`Estimate.depth_fault`. The innovation is the depth
    filter's (:meth:`DepthKalman.innovation`), on the differentiator path
    :func:`~gcs.control.depth_health.line_innovation`'s (``depth_noise_m``, ``depth_accel_m_s2``).
    """

    REPEAT_HOLD_S = 0.25  #: s

    def __init__(self, depth: Differentiator, attitude: Differentiator, position: Differentiator,
                 yaw_unwrapper: Unwrapper, depth_filter: DepthFilter | None = None,
                 yaw_rate_gyro: bool = False, health: DepthHealth | None = None,
                 depth_noise_m: float = 0.003, depth_accel_m_s2: float = 5.0) -> None:
        self.diff_depth, self.diff_att, self.diff_pos = depth, attitude, position
        self.yaw_unwrapper = yaw_unwrapper
        #: the Kalman depth stage replacing the depth differentiator (None: the differentiator)
        self.depth_filter = depth_filter
        #: the heading rate from the gyro (ATTITUDE's body rates) instead of the differentiator
        self.yaw_rate_gyro = yaw_rate_gyro
        # plain floats (nan: never measured): numpy's per-call overhead on 6 values is most
        # of the cost of a step; the arrays are built once, for the estimate
        self._eta = [math.nan] * 6
        self._eta_dot = [0.0] * 6
        self._depth_seen: float | None = None
        self._att_seen: float | None = None
        self._pos_seen: float | None = None
        self._depth_fed: float | None = None  # the last reading judged (fed, or rejected by the health monitor)
        self._depth_fed_t = -math.inf
        self.health = health
        self._rejected = False  # the last reading judged was not used
        self._r = depth_noise_m**2
        self._accel = depth_accel_m_s2
        # (t, depth) of the two last readings used (the differentiator path's prediction)
        self._used: tuple[tuple[float, float] | None, tuple[float, float] | None] = (None, None)
        self._measured: list[bool] = []  # the last estimate's measured axes, as an array and as indices not measured
        self._measured_arr: BoolVec = np.zeros(0, dtype=bool)
        self._unmeasured: list[int] = []

    def absorb(self, m: Measurement) -> None:
        """Take in ``m``'s new depth reading (and the IMU sample the depth filter predicts with)
        now, ahead of the step that will use it: :meth:`update` does this first, and skips
        what was taken in already. The sample loop calls it after each read, so the depth and
        IMU messages that follow an ATTITUDE are fused before the next attitude arrives, not
        on its command's path."""
        d = m.depth
        kf = self.depth_filter
        if kf is not None:
            kf.predict(m)
        if d is not None and d.t_rx != self._depth_seen and math.isfinite(d.value):  # (m.depth_m, inlined)
            depth = float(d.value)
            self._depth_seen = d.t_rx
            # (a repeat is the value judged last: already in eta when it was used, kept out when not)
            if depth != self._depth_fed or d.t_vehicle_s - self._depth_fed_t >= self.REPEAT_HOLD_S:
                # a repeat says nothing new of the sensor's noise: a stuck one is the
                # supervisor's depth_frozen_s, not a run of growing innovations here
                if depth != self._depth_fed:
                    self._rejected = self.health is not None and not self._healthy(d, depth)
                self._depth_fed, self._depth_fed_t = depth, d.t_vehicle_s
                if self._rejected:  # (and its repeats)
                    return
                self._eta[Z] = depth
                if kf is not None:
                    kf.correct(d, depth)
                else:
                    self._eta_dot[Z] = self.diff_depth.update(d.t_vehicle_s, [depth])[0]
                    self._used = (self._used[1], (d.t_vehicle_s, depth))

    def _healthy(self, d: Sample[float], depth: float) -> bool:
        """The health monitor's verdict on a new reading (True: use it; the first ones are)."""
        kf, (a, b) = self.depth_filter, self._used
        if kf is not None:
            got = kf.kalman.innovation(d.t_vehicle_s - kf.delay_s, depth)
        elif a is not None and b is not None and b[0] > a[0]:
            got = line_innovation(a, b, d.t_vehicle_s, depth, self._r, self._accel)
        else:
            got = None
        return got is None or self.health is None or self.health.judge(*got)

    def update(self, m: Measurement) -> Estimate:
        a, pos = m.attitude, m.position
        eta, eta_dot = self._eta, self._eta_dot
        kf = self.depth_filter
        self.absorb(m)
        if a is not None and a.t_rx != self._att_seen:
            self._att_seen = a.t_rx
            att = a.value
            roll, pitch, yaw = att.roll_rad, att.pitch_rad, att.yaw_rad
            yaw_c = self.yaw_unwrapper.update(yaw)
            eta[ROLL:YAW + 1] = roll, pitch, yaw  # (ROLL, PITCH, YAW are consecutive)
            eta_dot[ROLL:YAW + 1] = self.diff_att.update(a.t_vehicle_s, [roll, pitch, yaw_c])
            if self.yaw_rate_gyro:
                eta_dot[YAW] = euler_yaw_rate(att)
        if pos is not None and pos.t_rx != self._pos_seen:
            self._pos_seen = pos.t_rx
            x, y = pos.value.x_m, pos.value.y_m
            eta[X], eta[Y] = x, y
            eta_dot[X], eta_dot[Y] = self.diff_pos.update(pos.t_vehicle_s, [x, y])
        newest = -math.inf
        if self._depth_seen is not None and self._depth_seen > newest:
            newest = self._depth_seen
        if self._att_seen is not None and self._att_seen > newest:
            newest = self._att_seen
        state = None
        if kf is not None:
            state = kf.output(m)
            if state is not None:
                eta[Z], eta_dot[Z] = state.depth_m, state.rate_mps
        measured = list(map(math.isfinite, eta))
        if measured != self._measured:  # the measured axes change a few times a flight: one array each
            self._measured = measured
            self._measured_arr = np.array(measured)
            self._unmeasured = [i for i, ok in enumerate(measured) if not ok]
        shown = eta.copy()
        for i in self._unmeasured:
            shown[i] = 0.0
        return Estimate(shown, eta_dot.copy(), self._measured_arr.copy(), newest, state,
                        None if self.health is None else self.health.fault)


# -- reference ------------------------------------------------------------------------------
@dataclass(frozen=True, slots=True)
class Tracking:
    """Six floats each (see :class:`Estimate`)."""

    eta_d: list[float]  #: reference pose (m, rad)
    eta_d_dot: list[float]  #: reference rates
    e: list[float]  #: eta - eta_d, angles wrapped to (-pi, pi], 0 on axes not flown
    e_dot: list[float]  #: eta_dot - eta_d_dot, 0 on axes not flown


class ReferenceStage:
    """The reference trajectory and the tracking error.

    The trajectory is built from the first measurement (``build(eta)``), so a ``move``
    starts from the pose measured when the controller starts, as the profile documents.
    An axis flown but not measured yet (no attitude in the first period) is anchored, and
    the trajectory rebuilt, at its first measurement. A reference given up front is used
    as it is.
    """

    def __init__(self, build: Callable[[Vec], Reference6], axis_mask: BoolVec,
                 reference: Reference6 | None = None) -> None:
        self._build = build
        self.axis_mask = axis_mask
        self.reference = reference
        #: the pose the reference was built from (m, rad; None until the first step)
        self.anchor: Vec | None = None
        self._waiting = reference is None  # flown axes still to anchor
        self._anchored = np.zeros(6, dtype=bool)
        #: the flown axes as indices, for the per-step error (plain ints: no numpy per step)
        self._flown = tuple(i for i, on in enumerate(axis_mask.tolist()) if on)

    def _anchored_reference(self, est: Estimate) -> Reference6:
        """The reference, (re)built if this estimate measures axes not anchored yet."""
        new = est.measured & ~self._anchored
        ref = self.reference
        if ref is None or new.any():
            eta = np.array(est.eta, dtype=float)
            if self.anchor is None:
                self.anchor = eta.copy()
            self.anchor[new] = eta[new]
            self._anchored |= new
            ref = self.reference = self._build(self.anchor)
        self._waiting = not (self._anchored | ~self.axis_mask).all()
        return ref

    def _current(self, est: Estimate) -> Reference6:
        return self._anchored_reference(est) if self._waiting or self.reference is None else self.reference

    def retarget(self, est: Estimate, change: Callable[[Reference6], Reference6]) -> None:
        """The reference becomes ``change(reference)``, anchored on ``est`` first (new set points)."""
        self.reference = change(self._current(est))

    def holding(self, t_s: float) -> list[bool]:
        """Per axis: the reference holds a set point at ``t_s`` (s) (a constant, or a move that
        has arrived), as opposed to a trajectory still flying (the TUI's HOLD and SCRIPT)."""
        ref = self.reference
        if ref is None:
            return [False] * 6
        out = [False] * 6
        for i in range(6):
            tr = ref[i] if ref.active[i] else None
            out[i] = isinstance(tr, Constant) or (isinstance(tr, SmoothMove) and t_s >= tr.t_start + tr.duration_s)
        return out

    def track(self, t_s: float, est: Estimate) -> Tracking:
        ref = self._current(est)
        d, d_dot, _ = ref.sample(t_s)
        # plain floats: cheaper than arrays at n = 6
        eta, eta_dot = est.eta, est.eta_dot
        e = [0.0] * 6
        e_dot = [0.0] * 6
        for i in self._flown:
            e[i] = angle_error(eta[i], d[i]) if i in ANGLES else eta[i] - d[i]
            e_dot[i] = eta_dot[i] - d_dot[i]
        return Tracking([float(v) for v in d], [float(v) for v in d_dot], e, e_dot)


# -- supervisor -----------------------------------------------------------------------------
@dataclass(frozen=True, slots=True)
class Verdict:
    decision: Decision
    tau_eta: list[float]  #: the demand with the axes that may not be commanded at 0, heave envelope applied
    changed: bool  #: the state differs from the previous step's


class SupervisorStage:
    """Applies :class:`gcs.safety.Supervisor` to the demand (ages corrected by the link latency)."""

    def __init__(self, supervisor: Supervisor, axis_mask: BoolVec, period_s: float) -> None:
        self.supervisor = supervisor
        self.axis_mask = axis_mask
        self.period_s = period_s
        self.state = "ok"
        # what the mask says, once: plain bools per axis and whether each rate's source is flown
        self._mask = axis_mask.tolist()
        self._flown = {"attitude": self._mask[ROLL] or self._mask[PITCH] or self._mask[YAW], "depth": self._mask[Z]}

    def apply(self, m: Measurement, est: Estimate, tau_eta: Sequence[float]) -> Verdict:
        # A sample is older than its local receive time by the link's latency.
        lat = m.latency_s
        depth, depth_age = m.depth_m, m.depth_age_s + lat
        pos_age = m.position_age_s
        mask, flown = self._mask, self._flown
        decision = self.supervisor.check(m.now_s, m.link_age_s, depth_age, m.attitude_age_s + lat, depth,
                                         position_age_s=None if pos_age is None else pos_age + lat, latency_s=lat,
                                         rates=[r for r in m.rates if flown[r.source]], depth_fault=est.depth_fault)
        allowed = decision.mask.tolist()
        tau = [tau_eta[i] if mask[i] and allowed[i] else 0.0 for i in range(6)]
        # the heave envelope judges the depth predicted for when the demand acts
        tau[Z] = self.supervisor.limit_heave(depth, tau[Z], est.eta_dot[Z], depth_age + self.period_s)
        changed = decision.state != self.state
        self.state = decision.state
        return Verdict(decision, tau, changed)


# -- allocator and output -------------------------------------------------------------------
@dataclass(frozen=True, slots=True)
class Command:
    coefficients: list[float]  #: thruster coefficients M1..M6 in [-1, 1]
    axes: list[float]  #: ArduSub inputs (roll, pitch, yaw, throttle, forward, lateral) in [-1, 1]
    saturated: bool  #: the demand exceeded a thruster and was scaled down


class AllocatorStage:
    """Earth-frame demand -> body wrench (eq. 17) -> thruster coefficients (eq. 30) -> ArduSub inputs."""

    def __init__(self, allocator: Allocator) -> None:
        self.allocator = allocator

    def allocate(self, eta: Sequence[float], tau_eta: Sequence[float]) -> Command:
        coef, saturated = self.allocator.coefficients(body_wrench(eta, tau_eta))
        return Command(coef, axis_commands(coef), saturated)


@dataclass(frozen=True, slots=True)
class Sent:
    coefficients: list[float]  #: what the thrusters were asked for (zeros when neutral)
    saturated: bool  #: the output message had to clamp
    power_w: float  #: electrical power of those coefficients (W, T200 curve)


class OutputStage:
    """Sends the command, or neutral while the supervisor is latched, every period."""

    def __init__(self, output: Output, allocator: Allocator) -> None:
        self.output = output
        self.allocator = allocator  #: its current T200 curve gives the power (it follows the battery)

    def apply(self, cmd: Command, latched: bool, buttons: int = 0) -> Sent:
        """``buttons``: the vehicle's MANUAL_CONTROL.buttons bits with the command (0 when neutral)."""
        if latched:
            self.output.neutral()
            coef = [0.0] * 6
        else:
            self.output.send(cmd.axes, buttons)
            coef = cmd.coefficients
        power_w = self.allocator.curve.power_w
        power = float(sum(power_w(c) for c in coef))
        return Sent(coef, self.output.status.saturated, power)
