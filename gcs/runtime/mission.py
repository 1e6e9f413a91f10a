"""The mission: connect, check, arm, fly the control loop, and always leave the vehicle neutral.

Data flows one way each control period::

    telemetry (Vehicle) -> differentiators -> controller -> supervisor -> kinematics
      -> allocation -> output (MANUAL_CONTROL / RC override) -> link

Time comes from the clock only, so the same code runs in real time against a vehicle or a
SITL, and in lock step against the in-process simulator.
"""

from __future__ import annotations

import asyncio
import gc
import logging
import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from gcs.control import angle_error, axis_commands, body_wrench
from gcs.runlog import RunLog
from gcs.runtime.build import Plan
from gcs.runtime.session import Session, SessionError
from gcs.safety import Supervisor
from gcs.vehicle import VehicleError

log = logging.getLogger(__name__)

X, Y, Z, ROLL, PITCH, YAW = range(6)


from gcs.errors import MissionError


@dataclass
class LoopStats:
    steps: int = 0
    deadline_misses: int = 0
    miss_times_s: list[float] = field(default_factory=list)  #: mission times of the misses
    latency_ms: list[float] = field(default_factory=list)
    compute_ms: list[float] = field(default_factory=list)
    period_s: float = 0.1


@dataclass
class StepSnapshot:
    """What the last control step saw and did (for the TUI and the progress line)."""

    t_s: float = 0.0
    eta: np.ndarray = field(default_factory=lambda: np.full(6, np.nan))
    eta_d: np.ndarray = field(default_factory=lambda: np.full(6, np.nan))
    e: np.ndarray = field(default_factory=lambda: np.full(6, np.nan))
    eta_dot: np.ndarray = field(default_factory=lambda: np.full(6, np.nan))
    tau_eta: np.ndarray = field(default_factory=lambda: np.zeros(6))
    coefficients: np.ndarray = field(default_factory=lambda: np.zeros(6))
    xi: float = math.nan
    alpha: np.ndarray = field(default_factory=lambda: np.full(6, np.nan))
    s_r: np.ndarray = field(default_factory=lambda: np.full(6, np.nan))
    safety: str = "ok"
    saturated: bool = False


class Mission:
    """One mission on one vehicle.

    Parameters
    ----------
    plan : Plan
        The profile turned into ready objects (controller, differentiators, reference...).
    session : Session
        The connection (link, vehicle, output, clock) the mission flies on.
    runlog : RunLog or None
    """

    #: A repeated depth reading is fed to the differentiator as a new sample only this
    #: long (s) after the last one fed (a vehicle that holds still still gets updates).
    REPEAT_HOLD_S = 0.25

    def __init__(self, plan: Plan, session: Session, runlog: RunLog | None = None) -> None:
        self.plan = plan
        self.profile = plan.profile
        self.session = session
        self.vehicle = session.vehicle
        self.output = session.output
        self.clock = session.clock
        self.runlog = runlog
        self.supervisor = Supervisor(plan.safety)
        self.phase = "idle"
        self.stats = LoopStats(period_s=1.0 / plan.rate_hz)
        self.snapshot = StepSnapshot()
        self.messages: list[str] = []
        #: called as listener(text) for every note (what the operator should see)
        self.note_listeners: list[Callable[[str], None]] = []
        self.t_start: float | None = None  # clock time of mission t = 0
        self.t0_controller = 0.0  # mission time of the controller's (re)start
        self._stop_reason: str | None = None
        self._last_sat = False
        self._energy_j = 0.0
        self._depth_seen: float | None = None
        self._att_seen: float | None = None
        self._eta_dot = np.zeros(6)
        self._reboots_at_start = 0
        self._was_armed = False
        #: async callable(mission) -> common t0 (clock s), set by a fleet; None flies at once
        self.start_barrier = None
        self._gc_frozen = False
        session.note_listeners.append(self._log_event)  # the session's warnings reach events.log
        self._pos_seen: float | None = None
        self._depth_fed: float | None = None
        self._depth_fed_t = -math.inf
        self._eta_meas = np.full(6, np.nan)
        self._restart_request: float | None | bool = False
        self.history: dict[str, list] = {k: [] for k in ("t", "eta", "eta_d", "coef", "power")}

    # -- operator commands -----------------------------------------------------------------
    def note(self, text: str) -> None:
        self.messages.append(text)
        log.info(text)
        self._log_event(text)
        for listener in list(self.note_listeners):
            listener(text)

    def _log_event(self, text: str) -> None:
        if self.runlog is not None:
            self.runlog.event(self.clock.now(), text)

    def request_stop(self, reason: str = "stopped by operator") -> None:
        if self._stop_reason is None:
            self._stop_reason = reason

    def abort(self, reason: str = "abort") -> None:
        """Neutral at the next control step (within one period), then release and disarm."""
        if self.supervisor.latched_reason is None:
            self.note(f"stop: {reason}")
        self.supervisor.abort(self.clock.now(), reason)
        self.request_stop(reason)

    def restart_convergence(self, tb_s: float | None = None) -> None:
        """Restart the controller from the current state at the next step (new t0, optional new t_b)."""
        self._restart_request = tb_s if tb_s is not None else True

    # -- sequence --------------------------------------------------------------------------
    async def prepare(self) -> None:
        """Connect if needed, streams, MANUAL, arm (as the profile says)."""
        p = self.plan
        sess = self.session
        if not sess.connected:
            self.phase = "connecting"
            await sess.connect(p.connect_timeout_s)
        self.phase = "checking"
        await self.assert_streams()
        await self._require_depth()
        if p.uses_xy:
            await self._require_position()
        self.phase = "mode"
        await self.vehicle.set_mode("MANUAL")
        if p.arm and not self.vehicle.tm.armed:
            self.phase = "arming"
            await sess.arm(retry_for_s=p.arm_retry_s)  # notes "armed"

    async def assert_streams(self) -> None:
        await self.session.assert_streams(self.plan.rate_hz, self.plan.depth_msg_id, position=self.plan.uses_xy)

    async def _require_depth(self, wait_s: float = 3.0) -> None:
        """The profile's depth source must deliver; if another does, say which to use.

        A real ArduSub SITL reports its barometer as SCALED_PRESSURE, a BlueROV2's Bar30 is
        usually SCALED_PRESSURE2: a mission must not fly with heave neutral for want of it.
        """
        if not self.plan.axis_mask[Z]:
            return
        deadline = self.clock.now() + wait_s
        while self.vehicle.depth(self.plan.depth_source) is None:
            if self.clock.now() >= deadline:
                others = sorted(self.vehicle.tm.depth)
                hint = (f"; the vehicle does send {', '.join(others)}: set mission.depth_source to one of them"
                        if others else "")
                raise MissionError(f"no depth from {self.plan.depth_source} in {wait_s:g} s{hint}")
            await self.clock.sleep(0.05)

    async def _require_position(self, wait_s: float = 3.0) -> None:
        """x/y control needs LOCAL_POSITION_NED (a DVL or other positioning): refuse without it."""
        deadline = self.clock.now() + wait_s
        while self.vehicle.tm.position_ned is None:
            if self.clock.now() >= deadline:
                raise MissionError(
                    "x/y control needs a position, but the vehicle sends no LOCAL_POSITION_NED "
                    f"(none in {wait_s:g} s): ArduSub without a DVL or other positioning has none; "
                    "take x and y out of controller.axes"
                )
            await self.clock.sleep(0.05)

    async def run(self) -> str:
        """Prepare, fly, and shut down whatever happens. Returns why the mission ended.

        With :attr:`start_barrier` set (a fleet), every vehicle prepares first and all of
        them start their controllers at the common t0 the barrier returns.
        """
        try:
            await self.prepare()
            t0 = None
            if self.start_barrier is not None:
                self.phase = "waiting"
                try:
                    t0 = await self.start_barrier(self)
                except asyncio.BrokenBarrierError:
                    raise MissionError("another vehicle of the fleet failed to start") from None
            reason = await self.fly(t_start=t0)
        except (VehicleError, MissionError, SessionError) as exc:
            self.phase = "failed"
            self.note(f"mission failed: {exc}")
            raise MissionError(str(exc)) from None
        finally:
            await self.shutdown()
        return reason

    async def fly(self, t_start: float | None = None) -> str:
        """The fixed-rate control loop from ``t_start`` (clock s; default now). Returns the end reason."""
        p = self.plan
        period = 1.0 / p.rate_hz
        if not getattr(self.clock, "lock_step", False):
            # Real time: move what setup allocated out of the collector's way, so a full
            # collection does not stall every loop of the process for tens of ms.
            gc.collect()
            gc.freeze()
            self._gc_frozen = True
        if t_start is not None:
            await self.clock.sleep_until(t_start)
        self.phase = "running"
        self.t_start = self.clock.now() if t_start is None else t_start
        self._reboots_at_start = self.vehicle.reboots
        self._was_armed = self.vehicle.tm.armed
        k = 0
        started = False
        while True:
            t_k = self.t_start + k * period
            await self.clock.sleep_until(t_k)
            now = self.clock.now()
            if now - t_k > period:
                # Late by a whole period: count it, and skip the periods we lost so the
                # schedule stays fixed to the start instead of drifting.
                self.stats.deadline_misses += 1
                self.stats.miss_times_s.append(round(now - self.t_start, 3))
                k = int((now - self.t_start) / period)
            t_m = now - self.t_start
            self._check_vehicle(now)
            if self._stop_reason is not None:
                return self._stop_reason
            if t_m > p.duration_s + 1e-9:
                latched = self.supervisor.latched_reason
                return "mission complete" if latched is None else f"stopped: {latched}"
            self._step(t_m, now, start=not started)
            started = True
            k += 1

    def _check_vehicle(self, now: float) -> None:
        """Stop (latched neutral) if the vehicle rebooted or disarmed under us."""
        v = self.vehicle
        if v.reboots > self._reboots_at_start:
            self.abort("vehicle rebooted")
        elif self._was_armed and not v.tm.armed and self._stop_reason is None:
            self.abort("vehicle disarmed (its own failsafe or another station)")
        self._was_armed = self._was_armed or v.tm.armed

    def _measure(self) -> tuple[float, float, float | None, float | None]:
        """Feed new samples to the differentiators.

        Returns (depth age, attitude age, depth, position age or None when x/y are not flown).
        """
        p = self.plan
        now = self.clock.now()
        d = self.vehicle.depth(p.depth_source)
        a = self.vehicle.tm.attitude
        depth_age = math.inf if d is None else now - d.t_rx
        att_age = math.inf if a is None else now - a.t_rx
        depth = None
        if d is not None and math.isfinite(d.value):
            depth = float(d.value)
            if d.t_rx != self._depth_seen:
                self._depth_seen = d.t_rx
                self._eta_meas[Z] = depth
                # A stream faster than the sensor repeats its last reading (the Bar30 gives
                # ~10 Hz): feeding repeats as new samples would make a staircase of the
                # signal and of its derivative. A repeat counts only after REPEAT_HOLD_S.
                if depth != self._depth_fed or d.t_vehicle_s - self._depth_fed_t >= self.REPEAT_HOLD_S:
                    self._depth_fed, self._depth_fed_t = depth, d.t_vehicle_s
                    _, rate = p.diff_depth.update(d.t_vehicle_s, [depth])
                    self._eta_dot[Z] = rate[0]
        if a is not None and a.t_rx != self._att_seen:
            self._att_seen = a.t_rx
            roll, pitch, yaw = a.value.roll_rad, a.value.pitch_rad, a.value.yaw_rad
            yaw_c = p.yaw_unwrapper.update(yaw)
            self._eta_meas[ROLL], self._eta_meas[PITCH], self._eta_meas[YAW] = roll, pitch, yaw
            _, rates = p.diff_att.update(a.t_vehicle_s, [roll, pitch, yaw_c])
            self._eta_dot[ROLL], self._eta_dot[PITCH], self._eta_dot[YAW] = rates
        pos_age = None
        if self.plan.uses_xy:
            pos = self.vehicle.tm.position_ned
            pos_age = math.inf if pos is None else now - pos.t_rx
            if pos is not None and pos.t_rx != self._pos_seen:
                self._pos_seen = pos.t_rx
                self._eta_meas[X], self._eta_meas[Y] = pos.value.x_m, pos.value.y_m
                _, rates = p.diff_pos.update(pos.t_vehicle_s, [pos.value.x_m, pos.value.y_m])
                self._eta_dot[X], self._eta_dot[Y] = rates
        return depth_age, att_age, depth, pos_age

    def _step(self, t_m: float, now: float, start: bool) -> None:
        p = self.plan
        wall0 = time.perf_counter()
        depth_age, att_age, depth, pos_age = self._measure()
        eta = np.where(np.isfinite(self._eta_meas), self._eta_meas, 0.0)
        eta_d, eta_d_dot, _ = p.reference.sample(t_m)
        e = eta - eta_d
        for i in (ROLL, PITCH, YAW):
            e[i] = angle_error(eta[i], eta_d[i])
        e_dot = self._eta_dot - eta_d_dot
        e = np.where(p.axis_mask, e, 0.0)
        e_dot = np.where(p.axis_mask, e_dot, 0.0)

        if start:
            p.controller.start(t_m, e, e_dot, p.tb_s)
            self.t0_controller = t_m
        elif self._restart_request is not False:
            tb = None if self._restart_request is True else float(self._restart_request)
            p.controller.start(t_m, e, e_dot, tb)
            if tb is not None:
                p.tb_s = tb
            self.t0_controller = t_m
            self._restart_request = False
            self.note(f"convergence restarted at t = {t_m:.2f} s" + (f" with t_b = {tb:g} s" if tb else ""))

        # A sample is older than its local receive time by the link's latency.
        lat = self.vehicle.latency_s
        decision = self.supervisor.check(now, self.vehicle.link_age(), depth_age + lat, att_age + lat, depth,
                                         position_age_s=None if pos_age is None else pos_age + lat, latency_s=lat)
        if decision.state != self.snapshot.safety:
            self.note(f"safety: {decision.state}")
        out = p.controller.update(t_m, e, e_dot, saturated=self._last_sat)
        tau = np.where(p.axis_mask & decision.mask, out.tau_eta, 0.0)
        tau[Z] = self.supervisor.limit_heave(depth, tau[Z], self._eta_dot[Z], depth_age + lat + 1.0 / p.rate_hz)
        wrench = body_wrench(eta, tau)
        alloc = p.allocator.allocate(wrench)
        coef = alloc.coefficients
        axes = axis_commands(coef)
        if decision.latched:
            self.output.neutral()
            coef = np.zeros(6)
        else:
            self.output.send(axes)
        self._last_sat = bool(alloc.saturated)
        compute_ms = (time.perf_counter() - wall0) * 1e3
        newest = max(x for x in (self._depth_seen, self._att_seen, -math.inf) if x is not None)
        latency_ms = (self.clock.now() - newest) * 1e3 + compute_ms if math.isfinite(newest) else math.nan

        power = float(sum(p.curve.power_w(c) for c in coef))
        self._energy_j += power / p.rate_hz
        self.stats.steps += 1
        self.stats.compute_ms.append(compute_ms)
        self.stats.latency_ms.append(latency_ms)

        s = self.snapshot
        s.t_s, s.eta, s.eta_d, s.e, s.eta_dot = t_m, eta, eta_d, e, self._eta_dot.copy()
        s.tau_eta, s.coefficients, s.xi, s.alpha, s.s_r = tau, coef, out.xi, out.alpha, out.s_r
        s.safety, s.saturated = decision.state, bool(alloc.saturated or self.output.status.saturated)
        h = self.history
        h["t"].append(t_m)
        h["eta"].append(eta.copy())
        h["eta_d"].append(eta_d.copy())
        h["coef"].append(np.asarray(coef, dtype=float).copy())
        h["power"].append(power)
        if self.runlog is not None:
            pwm = self.vehicle.tm.servo_pwm.value if self.vehicle.tm.servo_pwm else (None,) * 6
            bat = self.vehicle.tm.battery.value.voltage_v if self.vehicle.tm.battery else None
            row = {
                "t_s": t_m,
                "depth_m": depth,
                "depth_d_m": eta_d[Z],
                "yaw_deg": math.degrees(eta[YAW]) % 360.0,
                "yaw_d_deg": math.degrees(eta_d[YAW]) % 360.0,
                "roll_deg": math.degrees(eta[ROLL]),
                "roll_d_deg": math.degrees(eta_d[ROLL]),
                "depth_rate_mps": self._eta_dot[Z],
                "yaw_rate_dps": math.degrees(self._eta_dot[YAW]),
                "roll_rate_dps": math.degrees(self._eta_dot[ROLL]),
                "xi": out.xi,
                "alpha_depth": out.alpha[Z],
                "alpha_yaw": out.alpha[YAW],
                "s_r_depth": out.s_r[Z],
                "s_r_yaw": out.s_r[YAW],
                "tau_z_n": tau[Z],
                "tau_roll_nm": tau[ROLL],
                "tau_yaw_nm": tau[YAW],
                "power_w": power,
                "latency_ms": latency_ms,
                "compute_ms": compute_ms,
                "safety": decision.state,
                "saturated": int(s.saturated),
                "battery_v": bat,
                "phase": self.phase,
            }
            for i in range(6):
                row[f"u{i + 1}"] = float(coef[i])
                row[f"pwm{i + 1}"] = pwm[i]
            self.runlog.row(row)

    async def shutdown(self) -> None:
        """Neutral, release overrides, then disarm if configured — whatever state we are in."""
        prev = self.phase
        self.phase = "stopping"
        try:
            await self.session.safe_stop(self.plan.disarm_at_end)
        finally:
            if self._gc_frozen:  # let a long-lived process (the TUI) free what this run held
                gc.unfreeze()
                self._gc_frozen = False
            if self._log_event in self.session.note_listeners:
                self.session.note_listeners.remove(self._log_event)
        self.phase = "failed" if prev == "failed" else "done"

    # -- results ---------------------------------------------------------------------------
    @property
    def energy_j(self) -> float:
        return self._energy_j
