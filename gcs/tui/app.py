"""The operator's terminal UI: a view of the runtime and a set of commands on it.

The app never runs a control loop of its own: missions are flown by
:func:`gcs.runtime.runner.fly` in a Textual worker, and the panels read the mission's
snapshot, the session's link statistics and the vehicle's telemetry from a 4 Hz refresh
timer. Between missions, while the operator holds the vehicle armed, the app sends
neutral sticks twice a second, because ArduSub disarms 3 s after the last pilot input
(FS_PILOT_INPUT); it is the same keep-alive a joystick GCS gives, never a demand.

Whatever way the app ends (quit, an exception, Ctrl-C), :meth:`GcsApp.shutdown_vehicle`
runs: neutral x3, release overrides, disarm, stop our heartbeat, close the link.

Launch: ``gcs tui --sitl`` (embedded simulator in real time) or ``gcs tui --connect URL``,
optionally ``--profile FILE``; see :func:`run_tui`. The session factory is injected, so
tests fly the lock-step simulator (``sim_session(profile, realtime=False)``).
"""

from __future__ import annotations

import asyncio
import contextlib
import logging
import math
import signal
import sys
from collections import deque
from collections.abc import Callable, Iterable, Iterator
from pathlib import Path
from typing import Any

from textual import on
from textual.app import App, ComposeResult, SystemCommand
from textual.binding import Binding
from textual.containers import Horizontal
from textual.css.query import NoMatches
from textual.reactive import var
from textual.screen import Screen
from textual.validation import ValidationResult, Validator
from textual.widgets import Footer, Input, Label, Static
from textual.worker import Worker

from gcs.profile import Profile, ProfileError, load_profile, parse_profile
from gcs.runtime.mission import Mission, MissionError
from gcs.runtime.runner import RunResult, fly, live_session, sim_session
from gcs.tui.edits import (
    CONTROLLER_LABELS,
    EditRefused,
    label,
    with_assignments,
    with_controller,
    with_differentiator,
    with_tb,
)
from gcs.tui.screens import ConfirmQuit, HelpScreen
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

__all__ = ["GcsApp", "run_tui", "default_profile", "BUILTIN_PROFILE", "SessionFactory"]

#: ``factory(profile) -> (session, simulator or None)``
SessionFactory = Callable[[Profile], tuple[Any, Any]]

DEFAULT_PROFILE = Path("profiles") / "paper-smcft-tb5.yaml"
#: Seconds between neutral keep-alives while held armed with no mission (ArduSub: 3 s timeout).
KEEPALIVE_S = 0.5
#: Panel refresh period, wall seconds.
REFRESH_S = 0.25

#: Used when no profile file is given and profiles/paper-smcft-tb5.yaml is not found:
#: the shipped tuned SMC-FT (profiles/tuned-smcft-50hz.yaml) without its comments.
BUILTIN_PROFILE: dict = {
    "name": "built-in-smcft",
    "description": "built-in defaults: SMC-FT, t_b = 5 s, 50 Hz, the paper's depth/heading sinusoids",
    "loop": {"rate_hz": 50},
    "controller": {
        "type": "smcft", "t_b_s": 5.0, "axes": ["z", "roll", "yaw"],
        "tau_limit": {"z": 80, "roll": 8, "yaw": 20},
        "smc": {"kappa": 5.0, "kd": {"z": 150, "roll": 2.0, "yaw": 2.5}, "ki": {"z": 0.5, "roll": 0.05, "yaw": 0.05},
                "switching": "sat", "boundary": {"z": 0.02, "roll": 0.05, "yaw": 0.05}},
        "tbg": {"alpha0": 1.005, "delta": 0.001, "alpha_c": {"z": 2.0, "roll": 4.0, "yaw": 2.0}},
    },
    "differentiator": {"type": "levant", "lipschitz": {"z": 0.5, "roll": 5.0, "yaw": 2.0}},
    "trajectory": {
        "z": {"type": "sinusoid", "offset": 0.50, "amplitude": 0.25, "period_s": 20, "phase_deg": 0},
        "yaw": {"type": "sinusoid", "offset_deg": 270, "amplitude_deg": 30, "period_s": 20, "phase_deg": 0},
        "roll": {"type": "constant", "value_deg": 0},
    },
    "mission": {"duration_s": 60, "arm": True, "disarm_at_end": True, "depth_source": "scaled_pressure2"},
    "safety": {"heartbeat_timeout_s": 2.0, "depth_stale_s": 0.5, "attitude_stale_s": 0.2,
               "min_depth_m": -0.2, "max_depth_m": 0.95},
    "sim": {"initial_depth_m": 0.2, "initial_yaw_deg": 240},
}


def default_profile(path: str | Path | None = None) -> Profile:
    """``path``, else ``profiles/paper-smcft-tb5.yaml`` (here or in the source tree), else built-in.

    Raises
    ------
    ProfileError
        The given (or found) file is not a valid profile.
    """
    if path is not None:
        return load_profile(path)
    for cand in (DEFAULT_PROFILE, Path(__file__).resolve().parents[2] / DEFAULT_PROFILE):
        if cand.is_file():
            return load_profile(cand)
    return parse_profile(BUILTIN_PROFILE, "<built-in>")


class EditValidator(Validator):
    """Runs one of :mod:`gcs.tui.edits` on the typed text; its refusal is the failure text."""

    def __init__(self, check: Callable[[str], object]) -> None:
        super().__init__()
        self.check = check

    def validate(self, value: str) -> ValidationResult:
        try:
            self.check(value)
        except EditRefused as err:
            return self.failure(err.reason)
        return self.success()


class GcsApp(App[int]):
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
        Binding("1", "controller('pid')", "PID", show=False),
        Binding("2", "controller('asmc')", "ASMC", show=False),
        Binding("3", "controller('smcft')", "SMC-FT", show=False),
        Binding("d", "toggle_differentiator", "Diff", show=False),
        Binding("b", "edit('tb')", "t_b"),
        Binding("g", "edit('set')", "Gains"),
        Binding("p", "edit('profile')", "Profile", show=False),
        Binding("c", "connect", "Connect", show=False),
        Binding("question_mark", "help", "Help"),
        Binding("q", "quit", "Quit"),
        Binding("ctrl+q", "quit", "Quit", show=False, priority=True),
        Binding("ctrl+c", "quit", "Quit", show=False, priority=True),
    ]

    #: The profile the next mission flies (every edit replaces it with a validated one).
    profile: var[Profile] = var(None, init=False)  # type: ignore[arg-type]

    def __init__(self, profile: Profile, session_factory: SessionFactory, *, profile_path: str | None = None) -> None:
        super().__init__()
        self.set_reactive(GcsApp.profile, profile)
        self.profile_path = profile_path or (profile.source if profile.source and not profile.source.startswith("<") else "")
        self.session, self.simulator = session_factory(profile)
        self.mission: Mission | None = None
        self.result: RunResult | None = None
        self.messages: deque[str] = deque(maxlen=200)
        self.link_state = "connecting"
        self.abort_reason: str | None = None
        self.hold_neutral = False
        self._vehicle_closed = False
        self._mission_worker: Worker | None = None
        self._keepalive_worker: Worker | None = None
        self._rx_meter = RateMeter(2.0)
        self._step_meter = RateMeter(2.0)
        self._hist_i = 0
        self._seen = {"mission": 0, "notes": 0, "statustext": 0}
        self.log_records: deque[str] = deque(maxlen=50)
        self._main_screen: Screen | None = None

    # -- layout ------------------------------------------------------------------------------
    def compose(self) -> ComposeResult:
        p = self.profile
        yield SafetyBanner(id="banner")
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
            yield Label("profile", classes="field")
            yield Input(self.profile_path, placeholder="profiles/paper-pid.yaml", id="profile", compact=True,
                        validate_on=())
        yield Static("", id="feedback")
        yield Static("", id="status")
        yield Static("", id="logs")
        yield Footer()

    def _w(self, selector: str, kind: type | None = None):  # noqa: ANN202
        """A widget of the main screen (``App.query_one`` would search a modal on top)."""
        screen = self._main_screen if self._main_screen is not None else self.screen
        return screen.query_one(selector, kind) if kind else screen.query_one(selector)

    def on_mount(self) -> None:
        self._main_screen = self.screen
        start = getattr(self.session.clock, "start", None)
        if callable(start):  # the real-time simulator clock runs in this loop
            start()
        self._show_profile(self.profile)
        self.say(f"profile {self.profile.name}: {label(self.profile.controller.type)}; "
                 "a arm, s start, Esc ABORT, ? help")
        self.action_connect()
        self.set_interval(REFRESH_S, self.refresh_panels)
        self.refresh_panels()

    async def on_unmount(self) -> None:
        await self.shutdown_vehicle()

    # -- state helpers -----------------------------------------------------------------------
    @staticmethod
    def _tb_text(p: Profile) -> str:
        return "" if p.controller.t_b_s is None else f"{p.controller.t_b_s:g}"

    def say(self, text: str) -> None:
        """One line for the operator (status line; the last 200 are kept in ``messages``)."""
        self.messages.append(text)
        with contextlib.suppress(Exception):  # before mount there is no status line yet
            self._w("#status", Static).update(text)

    @property
    def last_message(self) -> str:
        return self.messages[-1] if self.messages else ""

    def mission_active(self) -> bool:
        """A mission worker exists and has not finished (preparing, flying or stopping)."""
        return self._mission_worker is not None and not self._mission_worker.is_finished

    def _flying(self) -> bool:
        m = self.mission
        return self.mission_active() and m is not None and m.phase in ("running", "stopping")

    def armed_or_flying(self) -> bool:
        return bool(self.session.vehicle.tm.armed) or self.mission_active() or (
            self.simulator is not None and bool(getattr(self.simulator, "armed", False)))

    def watch_profile(self, profile: Profile) -> None:
        self._show_profile(profile)

    def _show_profile(self, p: Profile) -> None:
        with contextlib.suppress(Exception):
            self._w("#tb", Input).value = self._tb_text(p)
            self._w("#controller", ControllerPanel).view = controller_view(self.mission if self._flying() else None, p)

    # -- refresh -----------------------------------------------------------------------------
    def refresh_panels(self) -> None:
        """Copy the runtime's state into the panels (4 Hz, wall clock)."""
        if self._vehicle_closed or self._main_screen is None:
            return
        try:
            self._refresh_panels()
        except NoMatches:  # shutting down: the timer outlived the widgets
            pass

    def _refresh_panels(self) -> None:
        s, m, p = self.session, self.mission, self.profile
        now = s.clock.now()
        rx_rate = self._rx_meter.update(now, s.link.stats.rx)
        step_rate = self._step_meter.update(now, m.stats.steps) if m is not None and self._flying() else math.nan
        self._w("#banner", SafetyBanner).view = safety_view(s, m, p.safety.heartbeat_timeout_s, self.abort_reason)
        self._w("#link", LinkPanel).view = link_view(s, rx_rate, self.link_state)
        self._w("#telemetry", TelemetryPanel).view = telemetry_view(s, m, p)
        self._w("#controller", ControllerPanel).view = controller_view(m if self._flying() else None, p)
        self._w("#loop", LoopPanel).view = loop_view(m, p, step_rate)
        if m is not None:
            self._feed_charts(m)
            if m.runlog is not None:
                self._w("#logs", Static).update(f"logs: {m.runlog.dir}")
        else:
            self._w("#logs", Static).update(f"logs: a run directory under {p.logging.dir}/ at start")
        self._collect_messages()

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

    def _collect_messages(self) -> None:
        m = self.mission
        if m is not None and len(m.messages) > self._seen["mission"]:
            for text in m.messages[self._seen["mission"]:]:
                self.say(f"mission: {text}")
            self._seen["mission"] = len(m.messages)
        notes = self.session.notes
        if len(notes) < self._seen["notes"]:  # the session trims its list
            self._seen["notes"] = 0
        for text in notes[self._seen["notes"]:]:
            self.say(f"session: {text}")
        self._seen["notes"] = len(notes)
        st = self.session.vehicle.tm.statustext
        if len(st) < self._seen["statustext"]:
            self._seen["statustext"] = 0
        for _, _, text in st[self._seen["statustext"]:]:
            self.say(f"vehicle: {text}")
        self._seen["statustext"] = len(st)
        while self.log_records:
            self.say(self.log_records.popleft())

    # -- connection --------------------------------------------------------------------------
    def action_connect(self) -> None:
        if self.session.connected:
            self.say("already connected")
            return
        self.run_worker(self._connect(), group="connect", exclusive=True, exit_on_error=False)

    async def _connect(self) -> None:
        self.link_state = "connecting"
        try:
            await self.session.open()
            await self.session.connect(self.profile.connection.heartbeat_timeout_s)
        except Exception as exc:  # noqa: BLE001 - any failure is shown; c tries again
            self.link_state = "no link (c retries)"
            self.say(f"connect failed: {exc}")
            return
        self.link_state = "connected"
        self.say("connected: a arms, s starts a mission")
        if self._keepalive_worker is None:
            self._keepalive_worker = self.run_worker(self._keepalive(), group="keepalive", exit_on_error=False)

    async def _keepalive(self) -> None:
        """Neutral sticks while the operator holds the vehicle armed and no mission flies."""
        while not self._vehicle_closed:
            if self.hold_neutral and not self._flying():
                self.session.output.neutral()
            await self.session.clock.sleep(KEEPALIVE_S)

    # -- commands: vehicle -------------------------------------------------------------------
    def action_arm(self) -> None:
        if not self.session.connected:
            self.say("arm refused: not connected yet (c connects)")
            return
        if self.mission_active():
            self.say("a mission is running: it armed the vehicle itself")
            return
        self.abort_reason = None
        self.run_worker(self._arm(), group="arm", exclusive=True, exit_on_error=False)

    async def _arm(self) -> None:
        self.hold_neutral = True
        try:
            await self.session.arm()
        except Exception as exc:  # noqa: BLE001
            self.hold_neutral = False
            self.say(f"arm refused: {exc}")
            return
        self.say("ARMED: neutral held; s starts the mission, z disarms, Esc aborts")

    def action_disarm(self) -> None:
        self.hold_neutral = False
        if self.mission is not None and self.mission_active():
            self.mission.abort("operator disarm")
        self.run_worker(self.session.safe_stop(disarm=True), group="safe-stop", exit_on_error=False)
        self.say("disarm: neutral, release, disarm")

    def action_abort(self) -> None:
        """ABORT: neutral at once, release overrides, disarm — on every screen."""
        reason = "operator ABORT"
        self.hold_neutral = False
        self.abort_reason = reason
        if self.mission is not None and self.mission_active():
            self.mission.abort(reason)  # the loop sends neutral at its next step and stays latched
        if self.session.link.vehicle_sysid is not None:
            with contextlib.suppress(Exception):
                self.session.output.neutral()  # now, before any worker runs
        self.run_worker(self.session.safe_stop(disarm=True), group="safe-stop", exit_on_error=False)
        self.say("ABORT: neutral, overrides released, disarm sent")
        from textual.command import CommandPalette

        if isinstance(self.screen, CommandPalette):
            self.screen.dismiss()

    # -- commands: mission -------------------------------------------------------------------
    def action_start(self) -> None:
        if self.mission_active():
            self.say("a mission is already running (e ends it, Esc aborts)")
            return
        self.abort_reason = None
        self.mission = None
        self.result = None
        self._hist_i = 0
        self._seen["mission"] = 0
        self._step_meter.reset()
        for cid in ("#depth-chart", "#heading-chart"):
            self._w(cid, TraceChart).clear()
        profile = self.profile
        self.say(f"starting {label(profile.controller.type)} mission, {profile.mission.duration_s:g} s")
        self._mission_worker = self.run_worker(self._fly(profile), group="mission", exit_on_error=False)

    def _on_mission(self, m: Mission) -> None:
        self.mission = m

    async def _fly(self, profile: Profile) -> None:
        try:
            res = await fly(profile, self.session, profile.logging.dir, on_mission=self._on_mission)
        except MissionError as exc:
            self.say(f"mission failed: {exc}")
        except Exception as exc:  # noqa: BLE001 - never leave it commanded on a bug
            self.say(f"mission error: {exc!r}; vehicle sent neutral and disarmed")
            await self.session.safe_stop(disarm=True)
        else:
            self.result = res
            self.say(_summary(res))
        finally:
            if profile.mission.disarm_at_end or not self.session.vehicle.tm.armed:
                self.hold_neutral = False
            else:
                self.hold_neutral = True  # still armed by the profile's choice: keep it alive

    def action_stop(self) -> None:
        if self.mission is None or not self.mission_active():
            self.say("no mission running")
            return
        self.mission.request_stop("stopped by operator")
        self.say("stopping the mission: neutral, release" + (", disarm" if self.mission.plan.disarm_at_end else ""))

    def action_restart(self) -> None:
        m = self.mission
        if m is None or not self._flying():
            self.say("no mission running: s starts one")
            return
        if m.supervisor.latched_reason:
            self.say(f"cannot restart: safety latched ({m.supervisor.latched_reason})")
            return
        tb = self.profile.controller.t_b_s if m.plan.controller_type == "smcft" else None
        m.restart_convergence(tb)
        self.say("convergence restarted from the current state" + (f" with t_b = {tb:g} s" if tb else ""))

    # -- commands: profile -------------------------------------------------------------------
    def _refuse_during_mission(self, what: str) -> bool:
        if self.mission_active():
            self.say(f"{what} refused: a mission is running (e ends it first)")
            return True
        return False

    def action_controller(self, ctype: str) -> None:
        if self._refuse_during_mission("controller change"):
            return
        try:
            self.profile = with_controller(self.profile, ctype)
        except EditRefused as err:
            self.say(f"{CONTROLLER_LABELS.get(ctype, ctype)} refused: {err.reason}")
            return
        self.say(f"controller {label(ctype)}" +
                 (f", t_b {self.profile.controller.t_b_s:g} s" if self.profile.controller.t_b_s else ""))

    def action_toggle_differentiator(self) -> None:
        if self._refuse_during_mission("differentiator change"):
            return
        new = "euler" if self.profile.differentiator.type == "levant" else "levant"
        try:
            self.profile = with_differentiator(self.profile, new)
        except EditRefused as err:
            self.say(f"differentiator {new} refused: {err.reason}")
            return
        self.say(f"differentiator {new}")

    def action_edit(self, which: str) -> None:
        """Focus an input with its text selected, so what is typed replaces it."""
        inp = self._w(f"#{which}", Input)
        # Now, not via call_later (Widget.focus): keys typed right after b/g/p must land in
        # the input, never run as commands (an "a" in "abc" would arm).
        self.screen.set_focus(inp)
        inp.select_all()

    def action_help(self) -> None:
        if not isinstance(self.screen, HelpScreen):
            self.push_screen(HelpScreen())

    @on(Input.Changed, "#tb, #set")
    def _typed(self, event: Input.Changed) -> None:
        fb = self._w("#feedback", Static)
        res = event.validation_result
        if not event.value.strip() or not event.input.has_focus:  # not typed: a value set by the app
            fb.update("")
        elif res is not None and not res.is_valid:
            fb.update(f"refused: {'; '.join(res.failure_descriptions)}")
            fb.set_classes("-bad")
        else:
            fb.update("ok — Enter applies")
            fb.set_classes("-good")

    @on(Input.Submitted, "#tb")
    def _submit_tb(self, event: Input.Submitted) -> None:
        old = self._tb_text(self.profile)
        try:
            new = with_tb(self.profile, event.value)
        except EditRefused as err:
            event.input.value = old
            self.say(f"t_b {event.value.strip()!r} refused: {err.reason}; t_b stays {old or '-'} s")
        else:
            self.profile = new
            running = self._flying() and self.mission is not None and self.mission.plan.controller_type == "smcft"
            self.say(f"t_b = {new.controller.t_b_s:g} s" + ("; r restarts the convergence with it" if running else ""))
        self._done_typing()

    @on(Input.Submitted, "#set")
    def _submit_set(self, event: Input.Submitted) -> None:
        try:
            new = with_assignments(self.profile, event.value)
        except EditRefused as err:
            self.say(f"{event.value.strip()!r} refused: {err.reason}; nothing changed")
        else:
            if self.mission_active():
                self.say(f"set {event.value.strip()} (applies to the next mission)")
            else:
                self.say(f"set {event.value.strip()}")
            self.profile = new
            event.input.value = ""
        self._done_typing()

    @on(Input.Submitted, "#profile")
    def _submit_profile(self, event: Input.Submitted) -> None:
        if not self._refuse_during_mission("loading a profile"):
            self.load_profile_file(event.value.strip())
        self._done_typing()

    def load_profile_file(self, path: str) -> bool:
        """Replace the profile by the file at ``path``; on error keep the old one and say why."""
        try:
            new = load_profile(path)
        except ProfileError as err:
            self.say(f"profile refused: {err}")
            return False
        old = self.profile
        self.profile = new
        self.profile_path = path
        note = ""
        if new.connection != old.connection or new.sim != old.sim:
            note = " (its connection and sim sections apply at the next launch)"
        self.say(f"loaded {path}: {label(new.controller.type)}, {new.mission.duration_s:g} s{note}")
        return True

    def _done_typing(self) -> None:
        self._w("#feedback", Static).update("")
        self.screen.set_focus(None)  # back to command keys (a, s, Esc...) after Enter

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
        self.hold_neutral = False
        if self.mission is not None and self.mission_active():
            self.mission.abort("operator quit")
            with contextlib.suppress(Exception):
                await asyncio.wait_for(self._mission_worker.wait(), 10.0)  # type: ignore[union-attr]
        await self.shutdown_vehicle()
        self.exit(0)

    async def shutdown_vehicle(self) -> None:
        """Neutral x3, release, disarm, stop the heartbeat, close the link. Once; never raises."""
        if self._vehicle_closed:
            return
        self._vehicle_closed = True
        self.hold_neutral = False
        if self._keepalive_worker is not None:
            self._keepalive_worker.cancel()
        try:
            await self.session.close(disarm=True)
        except Exception as exc:  # noqa: BLE001
            self.messages.append(f"closing the session: {exc!r}")
        stop = getattr(self.session.clock, "stop", None)
        if callable(stop):
            with contextlib.suppress(Exception):
                await stop()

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
            yield SystemCommand(f"Controller {name}", f"Fly {name} next mission", lambda c=ctype: self.action_controller(c))
        yield SystemCommand("Differentiator Levant/Euler", "Toggle the differentiator (d)", self.action_toggle_differentiator)
        yield SystemCommand("Set t_b", "Type the SMC-FT convergence time (b)", lambda: self.action_edit("tb"))
        yield SystemCommand("Set gains", "Type key=value settings (g)", lambda: self.action_edit("set"))
        yield SystemCommand("Load profile", "Type a profile path (p)", lambda: self.action_edit("profile"))
        yield SystemCommand("Connect", "Connect to the vehicle again (c)", self.action_connect)


def _summary(res: RunResult) -> str:
    parts = [res.reason]
    for name, unit, scale, shown in (("depth", "m", 100.0, "cm"), ("yaw", "deg", 1.0, "deg")):
        a = res.metrics.get("axes", {}).get(name)
        if a and a.get(f"rmse_{unit}") is not None:
            parts.append(f"{name} RMSE {a[f'rmse_{unit}'] * scale:.2f} {shown}")
    if res.run_dir is not None:
        parts.append(f"logs in {res.run_dir}")
    return "; ".join(parts)


class _ToApp(logging.Handler):
    """Log records go to the app's status line instead of the terminal the TUI draws on."""

    def __init__(self, sink: deque) -> None:
        super().__init__(logging.WARNING)
        self.sink = sink

    def emit(self, record: logging.LogRecord) -> None:
        with contextlib.suppress(Exception):
            self.sink.append(f"{record.levelname.lower()}: {record.getMessage()}")


@contextlib.contextmanager
def _logging_into(app: GcsApp) -> Iterator[None]:
    root = logging.getLogger()
    saved = root.handlers[:]
    handler = _ToApp(app.log_records)
    root.handlers = [handler]
    try:
        yield
    finally:
        root.handlers = saved


def _on_signal(app: GcsApp, name: str) -> None:
    """SIGHUP/SIGTERM: stop the mission, leave the app, and so the vehicle neutral and disarmed."""
    app.messages.append(f"{name}: leaving the vehicle neutral and disarmed")
    if app.mission is not None and app.mission_active():
        app.mission.abort(name)
    app.exit(return_code=1)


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
    if sitl:
        def factory(p: Profile):  # noqa: ANN202
            return sim_session(p, realtime=True)
    elif connect:
        def factory(p: Profile):  # noqa: ANN202
            return live_session(p, connect), None
    else:
        print("gcs tui: needs --sitl or --connect URL", file=sys.stderr)
        return 2
    app = GcsApp(profile, factory, profile_path=profile_path)

    async def main() -> int | None:
        loop = asyncio.get_running_loop()
        for sig in (signal.SIGHUP, signal.SIGTERM):  # the tether's SSH session dropped, or kill
            with contextlib.suppress(NotImplementedError, RuntimeError, ValueError):
                loop.add_signal_handler(sig, _on_signal, app, sig.name)
        try:
            return await app.run_async()
        finally:
            await app.shutdown_vehicle()  # also after an exception or a cancelled run (SIGINT)

    with _logging_into(app):
        try:
            code = asyncio.run(main())
        except KeyboardInterrupt:
            return 1
    if app.return_code not in (None, 0):
        return int(app.return_code)
    return int(code or 0)
