"""The operator's terminal UI: a view of the runtime and a set of commands on it.

The app holds no safety state of its own: every command goes to a
:class:`gcs.runtime.operator.Operator` (connect, arm, disarm, start, stop, abort, restart,
shutdown; the keep-alive between missions and the neutral-on-exit guarantee live there),
and the panels read the mission's snapshot, the session's link statistics and the
vehicle's telemetry from a 4 Hz refresh timer. Lines for the operator (ours, the session's
notes, the mission's notes, the vehicle's STATUSTEXT) arrive through the operator's
listeners as they happen; why the last mission ended stays in its own line until ``x``.

Whatever way the app ends (quit, an exception, Ctrl-C, SIGHUP/SIGTERM),
:meth:`GcsApp.shutdown_vehicle` runs :meth:`Operator.shutdown`: neutral x3, release
overrides, disarm, stop our heartbeat, close the link. On SIGHUP/SIGTERM it runs before the
app is asked to exit, and a terminal that hung up is first pointed at /dev/null
(:func:`gcs.tui.startup.on_hangup`): nothing in Textual's teardown can keep the vehicle armed.

Launch: ``gcs tui --sitl`` (embedded simulator in real time) or ``gcs tui --connect URL``,
optionally ``--profile FILE`` (default: the shipped ``tuned-smcft-50hz.yaml``, package
data); see :func:`run_tui`. The session factory is injected, so tests fly the lock-step
simulator (``sim_session(profile, realtime=False)``).
"""

from __future__ import annotations

import asyncio
import contextlib
import math
import signal
import sys
from collections import deque
from collections.abc import Callable, Iterable
from pathlib import Path
from typing import Any

from textual.app import ComposeResult, SystemCommand
from textual.binding import Binding
from textual.containers import Horizontal
from textual.css.query import NoMatches
from textual.screen import Screen
from textual.widgets import Footer, Input, Label, Static

from gcs.profile import Profile, ProfileError
from gcs.runtime.mission import Mission
from gcs.runtime.operator import CommandRefused, Operator
from gcs.runtime.process import frozen_gc
from gcs.runtime.runner import RunResult, live_session, sim_session
from gcs.runtime.session import Session
from gcs.tui.calibration import start_calibration
from gcs.tui.driving import DrivingApp
from gcs.tui.editing import EditValidator
from gcs.tui.edits import (
    CONTROLLER_LABELS,
    label,
    with_assignments,
    with_tb,
)
from gcs.tui.identifying import start_identify
from gcs.tui.screens import ChecklistScreen, ConfirmQuit, HelpScreen, preflight_line
from gcs.tui.startup import DEFAULT_PROFILE, default_profile, logging_into, on_hangup
from gcs.tui.views import (
    RateMeter,
    controller_view,
    heading_deg,
    link_view,
    loop_view,
    safety_view,
    telemetry_view,
    wrap_deg,
)
from gcs.tui.widgets import ControllerPanel, LinkPanel, LoopPanel, SafetyBanner, TelemetryPanel, TraceChart

__all__ = ["GcsApp", "run_tui", "default_profile", "logging_into", "DEFAULT_PROFILE", "SessionFactory"]

#: ``factory(profile) -> (session, simulator or None)``
SessionFactory = Callable[[Profile], tuple[Session, Any]]
#: Panel refresh period, wall seconds.
REFRESH_S = 0.25


class GcsApp(DrivingApp):
    """The operator's UI on one session.

    Parameters
    ----------
    profile : Profile
        The mission profile the operator starts from.
    session_factory : callable
        ``factory(profile) -> (session, simulator or None)``; called once, here.
    profile_path : str, optional
        Shown in the profile input.
    """

    CSS_PATH = str(Path(__file__).with_name("app.tcss"))  # absolute: subclasses live elsewhere
    TITLE = "bluerov-gcs"
    AUTO_FOCUS = None  # keys are commands until the operator asks to type (b, g, p)

    BINDINGS = [
        Binding("escape", "abort", "ABORT", priority=True),
        Binding("ctrl+x", "abort", "ABORT", show=False, priority=True),
        Binding("a", "arm", "Arm"),
        Binding("z", "disarm", "Disarm"),
        Binding("s", "start", "Start"),
        Binding("e", "stop", "End"),
        Binding("r", "restart", "t0"),
        Binding("x", "dismiss", "Dismiss", show=False),
        Binding("1", "controller('pid')", "PID", show=False),
        Binding("2", "controller('asmc')", "ASMC", show=False),
        Binding("3", "controller('smcft')", "SMC-FT", show=False),
        Binding("d", "toggle_differentiator", "Diff", show=False),
        Binding("b", "edit('tb')", "t_b"),
        Binding("g", "edit('set')", "Gains"),
        Binding("t", "edit('target')", "Target"),
        Binding("p", "edit('profile')", "Profile", show=False),
        Binding("c", "connect", "Connect", show=False),
        Binding("k", "checklist", "Checks"),
        Binding("i", "identify", "Identify", show=False),
        Binding("question_mark", "help", "Help"),
        Binding("q", "quit", "Quit"),
        Binding("ctrl+q", "quit", "Quit", show=False, priority=True),
        Binding("ctrl+c", "quit", "Quit", show=False, priority=True),
        *DrivingApp.DRIVING_BINDINGS,
    ]

    def __init__(self, profile: Profile, session_factory: SessionFactory, *, profile_path: str | None = None) -> None:
        super().__init__(profile, profile_path)
        self.session, self.simulator = session_factory(profile)
        self.operator = Operator(self.session)
        #: WARNING+ log records waiting for the next refresh (see :func:`logging_into`)
        self.log_records: deque[str] = deque(maxlen=50)
        self._rx_meter = RateMeter(2.0)
        self._step_meter = RateMeter(2.0)
        self._hist_i = 0
        self._texts: dict[str, str] = {}  # what each status line shows (see _set_text)
        self._shown_obs: object = None  # the preflight observation whose failure opened the checklist
        self.operator.on_message.subscribe(self.say)

    # -- the operator's state, as the panels and the tests read it ---------------------------
    @property
    def mission(self) -> Mission | None:
        return self.operator.mission

    @property
    def result(self) -> RunResult | None:
        return self.operator.result

    @property
    def abort_reason(self) -> str | None:
        return self.operator.abort_reason

    def mission_active(self) -> bool:
        """A mission exists and has not finished (preparing, flying or stopping)."""
        return self.operator.mission_active()

    def armed_or_flying(self) -> bool:
        sim_armed = self.simulator is not None and bool(getattr(self.simulator, "armed", False))
        return self.operator.armed_or_flying() or sim_armed

    # -- layout ------------------------------------------------------------------------------
    def compose(self) -> ComposeResult:
        p = self.profile
        yield SafetyBanner(id="banner")
        yield Static("", id="ended")
        yield Static("", id="preflight")
        with Horizontal(id="top"):
            yield LinkPanel(id="link")
            yield TelemetryPanel(id="telemetry")
            yield ControllerPanel(id="controller")
        with Horizontal(id="middle"):
            yield TraceChart("depth", "m", id="depth-chart")
            yield TraceChart("heading", "deg", id="heading-chart")
            yield LoopPanel(id="loop")
        with Horizontal(id="commands"):
            yield Label("t_b s", classes="field")
            yield Input(self._tb_text(p), id="tb", compact=True, validate_on=("changed", "submitted"),
                        validators=[EditValidator(lambda t: with_tb(self.profile, t))])
            yield Label("set", classes="field")
            yield Input(placeholder="smc.kd.z=150 pid.kp=100 mission.duration_s=30", id="set", compact=True,
                        validate_on=("changed", "submitted"),
                        validators=[EditValidator(lambda t: with_assignments(self.profile, t))])
            yield Label("target", classes="field")
            yield Input(placeholder="depth=0.8 heading=90 tb=5", id="target", compact=True, validate_on=())
            yield Label("profile", classes="field")
            yield Input(self.profile_path, placeholder="profiles/paper-pid.yaml", id="profile", compact=True,
                        validate_on=())
        yield Static("", id="pilot")
        yield Static("", id="feedback")
        yield Static("", id="status")
        yield Static("", id="logs")
        yield Footer()

    def on_mount(self) -> None:
        self._main_screen = self.screen
        self._show_profile(self.profile)
        self.say(f"profile {self.profile.name}: {label(self.profile.controller.type)}; "
                 "a arm, s start, Esc ABORT, ? help")
        self.action_connect()
        self.set_interval(REFRESH_S, self.refresh_panels)
        self.refresh_panels()

    async def on_unmount(self) -> None:
        await self.shutdown_vehicle("the operator UI closed")

    # -- refresh -----------------------------------------------------------------------------
    def refresh_panels(self) -> None:
        """Copy the runtime's state into the panels (4 Hz, wall clock)."""
        if self.operator.closed or self._main_screen is None:
            return
        with contextlib.suppress(NoMatches):  # shutting down: the timer outlived the widgets
            self._refresh_panels()

    def _refresh_panels(self) -> None:
        s, op, p = self.session, self.operator, self.profile
        m = op.mission
        now = s.clock.now()
        rx_rate = self._rx_meter.update(now, s.link.stats.rx)
        step_rate = self._step_meter.update(now, m.stats.steps) if m is not None and op.flying() else math.nan
        self._w("#banner", SafetyBanner).view = safety_view(s, m, p.safety.heartbeat_timeout_s, op.abort_reason)
        self._show_end_reason()
        self._show_preflight()
        link = "no link (c retries)" if op.link_state == "no link" else op.link_state
        self._w("#link", LinkPanel).view = link_view(s, rx_rate, link)
        self._w("#telemetry", TelemetryPanel).view = telemetry_view(s, m, p)
        self._w("#controller", ControllerPanel).view = controller_view(m if op.flying() else None, p)
        self._w("#loop", LoopPanel).view = loop_view(m, p, step_rate)
        logs = self._w("#logs", Static)
        if m is not None:
            self._feed_charts(m)
            if m.runlog is not None:
                self._set_text(logs, f"logs: {m.runlog.dir}")
        else:
            self._set_text(logs, f"logs: a run directory under {p.logging.dir}/ at start")
        self.poll_pad_between_missions(now)
        self.show_pilot()
        while self.log_records:
            self.say(self.log_records.popleft())

    def _set_text(self, line: Static, text: str) -> None:
        """``line.update(text)`` only if the text changed: every update lays the screen out and
        repaints it, and these lines are set 4 times a second."""
        if self._texts.get(str(line.id)) != text:
            self._texts[str(line.id)] = text
            line.update(text)

    def _show_end_reason(self) -> None:
        """Why the last mission ended, in a line of its own that no later message replaces."""
        ended = self._w("#ended", Static)
        reason = self.operator.end_reason
        if reason is None:
            ended.display = False
            return
        self._set_text(ended, f"MISSION ENDED — {reason}   (x dismisses)")
        ended.display = True

    def _show_preflight(self) -> None:
        """The preflight's line: a failing check stays in view (it blocks start) until fixed.
        The checklist opens by itself once when a check has just failed."""
        op = self.operator
        checks = op.checks_for(self.profile)
        text, bad = preflight_line(checks, op.preflight_running())
        line = self._w("#preflight", Static)
        self._set_text(line, text)
        line.display = bool(text)
        line.set_class(bad, "-bad")
        if bad and op.preflight_obs is not self._shown_obs and self.screen is self._main_screen:
            self._shown_obs = op.preflight_obs
            self.action_checklist()

    def _feed_charts(self, m: Mission) -> None:
        h = m.history
        n = len(h["t"])
        if n <= self._hist_i:
            return
        depth = self._w("#depth-chart", TraceChart)
        head = self._w("#heading-chart", TraceChart)
        for i in range(self._hist_i, n):
            t, eta, eta_d = h["t"][i], h["eta"][i], h["eta_d"][i]
            depth.add(t, float(eta[2]), float(eta_d[2]))
            # heading drawn around its reference so a wrap through 0/360 does not jump
            ref = heading_deg(float(eta_d[5]))
            head.add(t, ref + wrap_deg(math.degrees(float(eta[5]) - float(eta_d[5]))), ref)
        self._hist_i = n
        depth.changed()
        head.changed()

    # -- commands: vehicle and mission (the operator decides; the app shows) -----------------
    def action_connect(self) -> None:
        self._command(lambda: self.operator.connect(self.profile.connection.heartbeat_timeout_s, self.profile))

    def action_checklist(self) -> None:
        """The preflight checklist for the current profile; r in it runs the checks again."""
        if not isinstance(self.screen, ChecklistScreen):
            op = self.operator
            self.push_screen(ChecklistScreen(lambda: (op.checks_for(self.profile), op.preflight_running()),
                                             lambda: self._command(lambda: op.rerun_preflight(self.profile)),
                                             self.action_calibrate))

    def action_identify(self) -> None:
        """``gcs identify``'s manoeuvre from here, then its fit (:mod:`gcs.tui.identifying`)."""
        self._command(lambda: start_identify(self))

    def action_calibrate(self) -> None:
        """The surface calibration (``gcs calibrate-surface`` on this session), disarmed only."""
        self._command(lambda: start_calibration(self))

    def action_arm(self) -> None:
        self._command(self.operator.arm)

    def action_disarm(self) -> None:
        self._command(self.operator.disarm)

    def action_abort(self) -> None:
        """ABORT: neutral at once, release overrides, disarm — on every screen."""
        self._command(self.operator.abort)
        from textual.command import CommandPalette

        if isinstance(self.screen, CommandPalette):
            self.screen.dismiss()

    def action_start(self) -> None:
        profile = self.profile
        if not self._command(lambda: self.operator.start(profile, pilot=self.pilot_for(profile))):
            return
        self._hist_i = 0
        self._step_meter.reset()
        for cid in ("#depth-chart", "#heading-chart"):
            self._w(cid, TraceChart).clear()
        self._show_end_reason()  # the last one's reason goes with the new start

    def action_stop(self) -> None:
        self._command(self.operator.stop)

    def action_restart(self) -> None:
        self._command(lambda: self.operator.restart(self.profile.controller.t_b_s))

    def action_dismiss(self) -> None:
        """The operator has read why the mission ended: clear that line."""
        if self.operator.dismiss_end_reason():
            self._show_end_reason()

    def action_help(self) -> None:
        if not isinstance(self.screen, HelpScreen):
            self.push_screen(HelpScreen())

    # -- quitting ----------------------------------------------------------------------------
    async def action_quit(self) -> None:
        if isinstance(self.screen, ConfirmQuit):
            return
        if self.armed_or_flying():
            self.push_screen(ConfirmQuit(), self._quit_answer)
        else:
            self.run_worker(self._leave(), group="quit", exclusive=True)

    def _quit_answer(self, yes: bool | None) -> None:
        if yes:
            self.run_worker(self._leave(), group="quit", exclusive=True)
        else:
            self.say("quit cancelled: still connected" + (", ARMED" if self.session.vehicle.tm.armed else ""))

    async def _leave(self) -> None:
        self.say("quitting: neutral, release, disarm, close")
        await self.shutdown_vehicle("operator quit")
        self.exit(0)

    def leave_on_signal(self, name: str) -> None:
        """SIGHUP/SIGTERM: abort (neutral now), the whole shutdown (release, disarm, close), and
        only then exit with code 1 — the vehicle does not wait on Textual's teardown."""
        self.say(f"{name}: leaving the vehicle neutral and disarmed")
        with contextlib.suppress(CommandRefused):
            self.operator.abort(name)

        async def leave() -> None:
            await self.shutdown_vehicle(name)
            self.exit(return_code=1)

        self.run_worker(leave(), group="signal")

    async def shutdown_vehicle(self, reason: str = "operator quit") -> None:
        """Abort any mission, neutral x3, release, disarm, close (:meth:`Operator.shutdown`), then
        the pad. Once; never raises."""
        await self.operator.shutdown(reason)
        self.close_pad()

    # -- command palette ---------------------------------------------------------------------
    def get_system_commands(self, screen: Screen) -> Iterable[SystemCommand]:
        yield from super().get_system_commands(screen)
        yield SystemCommand("ABORT", "Neutral, release overrides, disarm (Esc)", self.action_abort)
        yield SystemCommand("Arm", "MANUAL, arm, hold neutral (a)", self.action_arm)
        yield SystemCommand("Disarm", "Neutral, release, disarm (z)", self.action_disarm)
        yield SystemCommand("Start mission", "Fly the current profile (s)", self.action_start)
        yield SystemCommand("End mission", "Stop the running mission (e)", self.action_stop)
        yield SystemCommand("Restart convergence", "New t0 from the current state with t_b (r)", self.action_restart)
        for ctype, name in CONTROLLER_LABELS.items():  # not "label": that is the module's helper
            yield SystemCommand(f"Controller {name}", f"Fly {name} next mission",
                                lambda c=ctype: self.action_controller(c))
        yield SystemCommand("Differentiator Levant/Euler", "Toggle the differentiator (d)",
                            self.action_toggle_differentiator)
        yield SystemCommand("Set t_b", "Type the SMC-FT convergence time (b)", lambda: self.action_edit("tb"))
        yield SystemCommand("Set gains", "Type key=value settings (g)", lambda: self.action_edit("set"))
        yield SystemCommand("New target", "A depth / heading reached at t_b (t)", lambda: self.action_edit("target"))
        yield SystemCommand("Load profile", "Type a profile path (p)", lambda: self.action_edit("profile"))
        yield SystemCommand("Connect", "Connect to the vehicle again (c)", self.action_connect)
        yield SystemCommand("Preflight checklist", "The pre-dive checks; r runs them again (k)", self.action_checklist)


def run_tui(connect: str | None = None, sitl: bool = False, profile_path: str | None = None) -> int:
    """``gcs tui``: the embedded simulator in real time (``sitl``) or a vehicle at ``connect``.

    Returns the exit code: 0 after a normal quit, 2 on a bad profile or arguments (one line
    on stderr), 1 if the app crashed or was ended by SIGHUP/SIGTERM/SIGINT (the vehicle is
    still sent neutral, released and disarmed before the process ends).
    """
    try:
        profile = default_profile(profile_path)
    except ProfileError as err:
        print(f"gcs tui: {err}", file=sys.stderr)
        return 2
    factory: SessionFactory
    if sitl:
        def factory(p: Profile) -> tuple[Session, Any]:
            return sim_session(p, realtime=True)
    elif connect:
        url = connect

        def factory(p: Profile) -> tuple[Session, Any]:
            return live_session(p, url), None
    else:
        print("gcs tui: needs --sitl or --connect URL", file=sys.stderr)
        return 2
    app = GcsApp(profile, factory, profile_path=profile_path)

    async def main() -> int | None:
        loop = asyncio.get_running_loop()
        loop.add_signal_handler(signal.SIGTERM, app.leave_on_signal, "SIGTERM")  # kill
        with on_hangup(loop, app.leave_on_signal):  # the tether's SSH session dropped
            try:
                return await app.run_async()
            finally:
                await app.shutdown_vehicle("the operator UI ended")  # also after an exception or SIGINT

    # setup's objects out of the collector's way for the whole session (missions do not freeze)
    with logging_into(app.log_records), frozen_gc():
        try:
            code = asyncio.run(main())
        except KeyboardInterrupt:
            return 1
    if app.return_code not in (None, 0):
        return int(app.return_code or 0)
    return int(code or 0)
