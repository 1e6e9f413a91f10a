"""What the operator may do to the vehicle, in which state, and the guarantee it is left neutral.

An :class:`Operator` sits on one :class:`~gcs.runtime.session.Session` for as long as a
front end (the TUI) is open: it connects, arms, flies missions one after another with
:func:`gcs.runtime.runner.fly`, stops, aborts, restarts the convergence, and shuts down.
It runs on the caller's asyncio loop and knows nothing of any UI, so it is tested on the
lock-step simulator alone (``tests/app/test_operator.py``).

Two guarantees live here rather than in a UI:

* **Keep-alive.** While the operator holds the vehicle armed and no mission flies, neutral
  MANUAL_CONTROL goes out every :data:`KEEPALIVE_S` seconds: ArduSub disarms
  FS_PILOT_TIMEOUT (3 s) after the last pilot input. It is the keep-alive a joystick GCS
  gives, never a demand.
* **Preflight before a start.** :meth:`Operator.connect` with a profile runs the pre-dive
  check (:mod:`gcs.preflight`) before the session's own connect, and :meth:`Operator.start`
  refuses while it runs or while a check fails for the profile being started (the
  observation is re-checked against that profile: editing t_b needs no new connection).
* **Neutral on every exit.** :meth:`Operator.abort` sends neutral at once, then releases
  the overrides and disarms; :meth:`Operator.shutdown` (quit, SIGHUP/SIGTERM, an exception
  in the front end) aborts a flying mission, waits for it to leave the vehicle neutral, then
  neutral x3, release, disarm, stop our heartbeat, close the link. It runs once and never
  raises.

Every operator-visible line (our own, the session's notes, the running mission's notes, the
vehicle's STATUSTEXT) reaches :attr:`Operator.on_message` as it happens: nothing is
polled from the trimmed lists by index. Why the last mission ended is kept in
:attr:`Operator.end_reason` until :meth:`Operator.dismiss_end_reason`.
"""

from __future__ import annotations

import asyncio
import contextlib
import enum
import logging
from collections.abc import Coroutine
from pathlib import Path
from typing import Any

from gcs import measured
from gcs.errors import MissionError
from gcs.events import Event, Subscription
from gcs.pilot import PilotSource
from gcs.preflight import Check, Observation, failures, preflight, refusal, run_checks, summary
from gcs.profile import Profile
from gcs.runtime.mission import Mission
from gcs.runtime.runner import RunResult, fly, measured_feedforward, run_summary
from gcs.runtime.session import Session

__all__ = ["Operator", "OperatorState", "CommandRefused", "KEEPALIVE_S"]

log = logging.getLogger(__name__)

#: Seconds between neutral keep-alives while held armed with no mission (ArduSub: 3 s timeout).
KEEPALIVE_S = 0.5
#: Wall seconds :meth:`Operator.shutdown` waits for an aborted mission to leave the vehicle neutral.
MISSION_EXIT_WAIT_S = 10.0


class OperatorState(enum.Enum):
    """Where the operator is; :attr:`Operator.state` derives it from the facts each time."""

    DISCONNECTED = "disconnected"  # no vehicle yet, or the connection failed
    CONNECTING = "connecting"
    CONNECTED = "connected"  # a vehicle that obeys us; disarmed, no mission
    ARMED_IDLE = "armed-idle"  # armed (or arming) by the operator, no mission: keep-alive neutral
    FLYING = "flying"  # a mission is preparing or running
    STOPPING = "stopping"  # the mission was told to stop or abort and has not finished yet
    CLOSED = "closed"  # shut down: the vehicle was left neutral, released (and disarmed)


class CommandRefused(Exception):
    """A command the current state does not allow; ``reason`` says why, for the operator."""

    def __init__(self, command: str, reason: str) -> None:
        super().__init__(f"{command} refused: {reason}")
        self.command = command
        self.reason = reason


class Operator:
    """The operator's commands on one session, and the neutral-on-exit guarantee.

    Commands are plain calls made from the running asyncio loop: they check the state,
    start the work as a task and return the line to show the operator, or raise
    :class:`CommandRefused` saying why not. Outcomes arrive later through
    :attr:`on_message`.

    Parameters
    ----------
    session : Session
        The connection; the operator closes it in :meth:`shutdown`.
    keepalive_s : float
        Period of the neutral keep-alive while held armed (s, session clock).
    """

    def __init__(self, session: Session, *, keepalive_s: float = KEEPALIVE_S) -> None:
        self.session = session
        self.keepalive_s = keepalive_s
        #: (text) of every line the operator should see; a failing subscriber stops no command
        self.on_message: Event[[str]] = Event("operator message", isolate=True)
        self.mission: Mission | None = None
        self.result: RunResult | None = None
        #: why the last mission ended; kept until :meth:`dismiss_end_reason`
        self.end_reason: str | None = None
        #: set by :meth:`abort` until the next arm or start (the safety banner shows it)
        self.abort_reason: str | None = None
        self.hold_neutral = False
        self.closed = False
        self._connect_failed = False
        self._stop_asked = False
        self._mission_task: asyncio.Task[None] | None = None
        self._connect_task: asyncio.Task[None] | None = None
        self._keepalive_task: asyncio.Task[None] | None = None
        self._tasks: set[asyncio.Task[None]] = set()
        self._shutdown_task: asyncio.Future[None] | None = None
        self._clock_started = False
        #: the last pre-dive check: what it saw, and its lines for the profile it ran with
        self.preflight_obs: Observation | None = None
        self.preflight_checks: list[Check] | None = None
        self._checking = False
        self._subs = [session.on_note.subscribe(self._on_session_note),
                      session.vehicle.on_statustext.subscribe(self._on_statustext)]
        self._mission_notes: Subscription | None = None

    # -- messages ----------------------------------------------------------------------------
    def say(self, text: str) -> None:
        """Hand ``text`` to every subscriber; a failing one never stops a command or a shutdown."""
        self.on_message.emit(text)

    def _on_session_note(self, text: str) -> None:
        self.say(f"session: {text}")

    def _on_statustext(self, t_rx: float, severity: int, text: str) -> None:
        self.say(f"vehicle: {text}")

    def _on_mission_note(self, text: str) -> None:
        self.say(f"mission: {text}")

    def dismiss_end_reason(self) -> bool:
        """Forget why the last mission ended (the operator has read it); False if there was none."""
        had = self.end_reason is not None
        self.end_reason = None
        return had

    # -- state -------------------------------------------------------------------------------
    def mission_active(self) -> bool:
        """A mission task exists and has not finished (preparing, flying or stopping)."""
        return self._mission_task is not None and not self._mission_task.done()

    def flying(self) -> bool:
        """A mission is in its control loop (running) or leaving it (stopping)."""
        m = self.mission
        return self.mission_active() and m is not None and m.phase in ("running", "stopping")

    @property
    def state(self) -> OperatorState:
        """Derived from the facts (tasks, link, the vehicle's armed flag), so it never goes stale."""
        if self.closed:
            return OperatorState.CLOSED
        if self.mission_active():
            m = self.mission
            stopping = self._stop_asked or (m is not None and m.phase == "stopping")
            return OperatorState.STOPPING if stopping else OperatorState.FLYING
        if self._connect_task is not None and not self._connect_task.done():
            return OperatorState.CONNECTING
        if not self.session.connected:
            return OperatorState.DISCONNECTED
        if self.hold_neutral or self.session.vehicle.tm.armed:
            return OperatorState.ARMED_IDLE
        return OperatorState.CONNECTED

    @property
    def link_state(self) -> str:
        """The connection as the link panel says it."""
        if self.session.connected:
            return "connected"
        if self._connect_failed and self.state is OperatorState.DISCONNECTED:
            return "no link"
        return "connecting"

    def armed_or_flying(self) -> bool:
        """The vehicle says it is armed, we hold it armed, or a mission is under way."""
        return bool(self.session.vehicle.tm.armed) or self.hold_neutral or self.mission_active()

    # -- tasks -------------------------------------------------------------------------------
    def _spawn(self, coro: Coroutine[Any, Any, None], name: str) -> asyncio.Task[None]:
        task = asyncio.get_running_loop().create_task(coro, name=f"operator-{name}")
        self._tasks.add(task)
        task.add_done_callback(self._task_done)
        return task

    def _task_done(self, task: asyncio.Task[None]) -> None:
        self._tasks.discard(task)
        if not task.cancelled() and task.exception() is not None:  # retrieved: never lost in a log
            self.say(f"error in {task.get_name()}: {task.exception()!r}")

    def _running(self, command: str) -> None:
        """Refuse after shutdown; otherwise make sure the clock and the keep-alive run."""
        if self.closed:
            raise CommandRefused(command, "the operator has shut down")
        if not self._clock_started:
            self._clock_started = True
            start = getattr(self.session.clock, "start", None)
            if callable(start):  # the real-time simulator's clock runs in this loop
                start()
        if self._keepalive_task is None:
            self._keepalive_task = self._spawn(self._keepalive(), "keepalive")

    async def _keepalive(self) -> None:
        """Neutral sticks while the operator holds the vehicle armed and no mission flies."""
        while not self.closed:
            if self.hold_neutral and not self.flying() and self.session.link.vehicle_sysid is not None:
                with contextlib.suppress(Exception):  # a failing transport: keep trying, it may come back
                    self.session.output.neutral()
            await self.session.clock.sleep(self.keepalive_s)

    # -- commands: connection and vehicle ----------------------------------------------------
    def connect(self, heartbeat_timeout_s: float, profile: Profile | None = None) -> str:
        """Wait for the vehicle's heartbeat (s) and check it obeys us, in the background; with
        a ``profile``, the pre-dive check first (its lines, then the session's connect)."""
        self._running("connect")
        if self.session.connected:
            raise CommandRefused("connect", "already connected")
        if self._connect_task is not None and not self._connect_task.done():
            raise CommandRefused("connect", "already connecting")
        self._connect_task = self._spawn(self._connect(heartbeat_timeout_s, profile), "connect")
        return "connecting" + (": preflight checks first" if profile is not None else "")

    def preflight_running(self) -> bool:
        return self._checking

    def checks_for(self, profile: Profile) -> list[Check] | None:
        """The last pre-dive check's lines for ``profile`` (None before one ran)."""
        return None if self.preflight_obs is None else run_checks(self.preflight_obs, profile)

    def rerun_preflight(self, profile: Profile) -> str:
        """Run the pre-dive check again (the vehicle may have finished booting, been turned...)."""
        self._running("preflight")
        if self.mission_active():
            raise CommandRefused("preflight", "a mission is running: the checks are for before it")
        if self.preflight_running() or self.state is OperatorState.CONNECTING:
            raise CommandRefused("preflight", "already checking")
        self._checking = True  # from now: a start must not slip in before the task runs
        self._spawn(self._rerun(profile), "preflight")
        return "preflight: checking the vehicle"

    async def _rerun(self, profile: Profile) -> None:
        await self._preflight(profile)

    async def _preflight(self, profile: Profile) -> Observation:
        self._checking = True
        try:
            obs, checks = await preflight(self.session, profile)
        finally:
            self._checking = False
        self.preflight_obs, self.preflight_checks = obs, checks
        self.say(f"preflight: {summary(checks)}" + (" — start is blocked" if failures(checks) else ""))
        for c in checks:
            if c.level != "ok":
                self.say(f"preflight: {c.line()}")
        return obs

    async def _connect(self, heartbeat_timeout_s: float, profile: Profile | None = None) -> None:
        self._connect_failed = False
        try:
            await self.session.open()
            if profile is not None:
                obs = await self._preflight(profile)
                if obs.error is not None:
                    raise MissionError(obs.error)
            await self.session.connect(heartbeat_timeout_s)
        except Exception as exc:  # any failure is shown; connecting again is allowed
            self._connect_failed = True
            self.say(f"connect failed: {exc}")
            return
        self.say("connected")

    def arm(self) -> str:
        """MANUAL, neutral, arm; then hold neutral (keep-alive) until a mission or a disarm."""
        self._running("arm")
        if not self.session.connected:
            raise CommandRefused("arm", "not connected yet")
        if self.mission_active():
            raise CommandRefused("arm", "a mission is running: it armed the vehicle itself")
        self.abort_reason = None
        self.hold_neutral = True  # from now: the arm sequence itself takes longer than 3 s
        self._spawn(self._arm(), "arm")
        return "arming: MANUAL, neutral, arm"

    async def _arm(self) -> None:
        try:
            await self.session.arm()
        except Exception as exc:  # the vehicle's refusal, shown to the operator
            self.hold_neutral = False
            self.say(f"arm refused: {exc}")
            return
        self.say("ARMED: neutral held")

    def disarm(self) -> str:
        """Stop any mission, neutral, release overrides, disarm."""
        self._running("disarm")
        self.hold_neutral = False
        if self.mission is not None and self.mission_active():
            self._stop_asked = True
            self.mission.abort("operator disarm")
        self._spawn(self.session.safe_stop(disarm=True), "disarm")
        return "disarm: neutral, release, disarm"

    def abort(self, reason: str = "operator ABORT") -> str:
        """Neutral now, then release overrides and disarm — allowed in every state but closed."""
        if self.closed:
            raise CommandRefused("abort", "the operator has shut down (the vehicle was left neutral)")
        self.hold_neutral = False
        self.abort_reason = reason
        if self.mission is not None and self.mission_active():
            self._stop_asked = True
            self.mission.abort(reason)  # the loop sends neutral at its next step and stays latched
        if self.session.link.vehicle_sysid is not None:
            with contextlib.suppress(Exception):  # a failing transport must not stop the disarm below
                self.session.output.neutral()  # now, before any task runs
        self._spawn(self.session.safe_stop(disarm=True), "abort")
        return "ABORT: neutral, overrides released, disarm sent"

    # -- commands: missions ------------------------------------------------------------------
    def start(self, profile: Profile, out_dir: str | Path | None = None, pilot: PilotSource | None = None) -> str:
        """Fly ``profile`` (run logs under ``out_dir``, default its ``logging.dir``) with ``pilot``'s sticks."""
        self._running("start")
        if self.mission_active():
            raise CommandRefused("start", "a mission is already running")
        if self.preflight_running():
            raise CommandRefused("start", "the preflight checks are still running")
        checks = self.checks_for(profile)
        reason = None if checks is None else refusal(checks)
        if reason is not None:
            raise CommandRefused("start", f"{reason} (k: the checklist, r in it re-runs)")
        self.abort_reason = None
        self.end_reason = None
        self.mission = None
        self.result = None
        self._stop_asked = False
        out = profile.logging.dir if out_dir is None else out_dir
        self._mission_task = self._spawn(self._fly(profile, out, pilot), "mission")
        return f"starting {profile.controller.type} mission, {profile.mission.length_text}"

    def _on_mission(self, m: Mission) -> None:
        self.mission = m
        self._mission_notes = m.on_note.subscribe(self._on_mission_note)
        measured_feedforward(m, self.preflight_obs)

    async def _fly(self, profile: Profile, out_dir: str | Path, pilot: PilotSource | None) -> None:
        try:
            res = await fly(profile, self.session, out_dir, on_mission=self._on_mission, pilot=pilot)
        except MissionError as exc:
            self._ended(f"mission failed: {exc}")
        except asyncio.CancelledError:
            self._ended("mission cancelled at shutdown")
            raise
        except Exception as exc:  # never leave it commanded on a bug
            self._ended(f"mission error: {exc!r}; vehicle sent neutral and disarmed")
            await self.session.safe_stop(disarm=True)
        else:
            self.result = res
            self._ended(run_summary(res))
            if (line := measured.after_run(self.preflight_obs, res.run_dir)) is not None:  # for the next check
                self.say(line)
        finally:
            if self._mission_notes is not None:
                self._mission_notes.close()
            # still armed by the profile's choice (no disarm at the end): keep it alive, unless
            # the operator stopped it by abort/disarm or is shutting down
            keep = not (profile.mission.disarm_at_end or self._stop_asked or self.closed)
            self.hold_neutral = keep and bool(self.session.vehicle.tm.armed)

    def _ended(self, reason: str) -> None:
        self.end_reason = reason
        self.say(reason)

    def stop(self) -> str:
        """End the running mission: neutral, release, disarm as its profile says."""
        self._running("stop")
        if self.mission is None or not self.mission_active():
            raise CommandRefused("stop", "no mission running")
        self._stop_asked = True
        self.mission.request_stop("stopped by operator")
        disarm = ", disarm" if self.mission.plan.disarm_at_end else ""
        return f"stopping the mission: neutral, release{disarm}"

    def _flying_mission(self, command: str) -> Mission:
        """The mission a command acts on: flying, its safety not latched (else refused)."""
        self._running(command)
        m = self.mission
        if m is None or not self.flying():
            raise CommandRefused(command, "no mission running")
        if m.supervisor.latched_reason:
            raise CommandRefused(command, f"safety latched ({m.supervisor.latched_reason})")
        return m

    def restart(self, tb_s: float | None) -> str:
        """Restart the convergence from the current state now, SMC-FT with ``tb_s`` (s) if given."""
        m = self._flying_mission("restart")
        tb = tb_s if m.plan.controller_type == "smcft" else None
        m.restart_convergence(tb)
        return "convergence restarted from the current state" + (f" with t_b = {tb:g} s" if tb else "")

    def set_target(self, depth_m: float | None = None, heading_rad: float | None = None,
                   tb_s: float | None = None) -> str:
        """A new depth (m) and/or heading (rad) reached at t_b from now
        (:meth:`gcs.runtime.mission.Mission.set_target`); refused with its reason."""
        m = self._flying_mission("target")
        try:
            return m.set_target(depth_m, heading_rad, tb_s)
        except ValueError as exc:
            raise CommandRefused("target", str(exc)) from None

    # -- the end -----------------------------------------------------------------------------
    async def shutdown(self, reason: str = "operator quit") -> None:
        """Abort a mission, neutral x3, release, disarm, stop heartbeat and clock, close. Once; never
        raises. A second call (a SIGHUP during a quit) waits for the first one to finish, and a
        caller cancelled while waiting leaves it running."""
        if self._shutdown_task is None:
            self.closed = True  # from now every command is refused
            self._shutdown_task = asyncio.ensure_future(self._shutdown(reason))
        await asyncio.shield(self._shutdown_task)

    async def _shutdown(self, reason: str) -> None:
        self.hold_neutral = False
        task = self._mission_task
        if self.mission is not None and task is not None and not task.done():
            self._stop_asked = True
            self.mission.abort(reason)
            with contextlib.suppress(Exception, asyncio.CancelledError):
                await asyncio.wait_for(asyncio.shield(task), MISSION_EXIT_WAIT_S)
        for t in list(self._tasks):
            t.cancel()
        try:
            await self.session.close(disarm=True)
        except Exception as exc:  # closing must go on to the clock and the listeners
            self.say(f"closing the session: {exc!r}")
        stop = getattr(self.session.clock, "stop", None)
        if callable(stop) and self._clock_started:
            with contextlib.suppress(Exception):
                await stop()
        for sub in self._subs:
            sub.close()
