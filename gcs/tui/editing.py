"""The profile half of the operator UI: the controller keys and the t_b / set / target / profile inputs.

:class:`EditingApp` is the base of :class:`gcs.tui.app.GcsApp`. Every edit goes through
:mod:`gcs.tui.edits`, so the profile the next mission flies is always a validated one; a
refused edit keeps the old profile and says why. Between missions only: a running mission
keeps the profile it started with (a new t_b applies to it through ``r``, the restart).
"""

from __future__ import annotations

import contextlib
import math
from collections import deque
from collections.abc import Callable
from typing import Any, TypeVar

from textual import on
from textual.app import App, ScreenStackError
from textual.css.query import NoMatches
from textual.screen import Screen
from textual.validation import ValidationResult, Validator
from textual.widget import Widget
from textual.widgets import Input, Static

from gcs.profile import Profile, ProfileError, load_profile
from gcs.runtime.operator import CommandRefused, Operator
from gcs.tui.edits import (
    CONTROLLER_LABELS,
    EditRefused,
    label,
    parse_target,
    with_assignments,
    with_controller,
    with_differentiator,
    with_tb,
)
from gcs.tui.views import controller_view
from gcs.tui.widgets import ControllerPanel

__all__ = ["EditingApp", "EditValidator"]

W = TypeVar("W", bound=Widget)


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


class EditingApp(App[int]):
    """The profile commands and the status line, on an :class:`Operator` the subclass sets."""

    operator: Operator

    def __init__(self, profile: Profile, profile_path: str | None = None) -> None:
        super().__init__()
        self._profile = profile
        src = profile.source
        self.profile_path = profile_path or (src if src and not src.startswith("<") else "")
        #: the last 200 lines shown on the status line (the app's own record of what it said)
        self.messages: deque[str] = deque(maxlen=200)
        self._main_screen: Screen[Any] | None = None

    @property
    def profile(self) -> Profile:
        """The profile the next mission flies (every edit replaces it with a validated one)."""
        return self._profile

    @profile.setter
    def profile(self, profile: Profile) -> None:
        self._profile = profile
        self._show_profile(profile)

    def _w(self, selector: str, kind: type[W]) -> W:
        """A widget of the main screen (``App.query_one`` would search a modal on top)."""
        screen = self._main_screen if self._main_screen is not None else self.screen
        return screen.query_one(selector, kind)

    def say(self, text: str) -> None:
        """One line for the operator on the status line (also kept in ``messages``)."""
        self.messages.append(text)
        with contextlib.suppress(NoMatches, ScreenStackError):  # before mount / after unmount: no status line
            self._w("#status", Static).update(text)

    @property
    def last_message(self) -> str:
        return self.messages[-1] if self.messages else ""

    @staticmethod
    def _tb_text(p: Profile) -> str:
        return "" if p.controller.t_b_s is None else f"{p.controller.t_b_s:g}"

    def _show_profile(self, p: Profile) -> None:
        with contextlib.suppress(NoMatches):
            self._w("#tb", Input).value = self._tb_text(p)
            live = self.operator.mission if self.operator.flying() else None
            self._w("#controller", ControllerPanel).view = controller_view(live, p)

    def _refuse_during_mission(self, what: str) -> bool:
        if self.operator.mission_active():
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
            m = self.operator.mission
            running = self.operator.flying() and m is not None and m.plan.controller_type == "smcft"
            self.say(f"t_b = {new.controller.t_b_s:g} s" + ("; r restarts the convergence with it" if running else ""))
        self._done_typing()

    @on(Input.Submitted, "#set")
    def _submit_set(self, event: Input.Submitted) -> None:
        try:
            new = with_assignments(self.profile, event.value)
        except EditRefused as err:
            self.say(f"{event.value.strip()!r} refused: {err.reason}; nothing changed")
        else:
            if self.operator.mission_active():
                self.say(f"set {event.value.strip()} (applies to the next mission)")
            else:
                self.say(f"set {event.value.strip()}")
            self.profile = new
            event.input.value = ""
        self._done_typing()

    @on(Input.Submitted, "#target")
    def _submit_target(self, event: Input.Submitted) -> None:
        """A new depth / heading for the flying mission, reached at t_b (Operator.set_target)."""
        try:
            depth, heading_deg, tb = parse_target(event.value)
            self.say(self.operator.set_target(depth, None if heading_deg is None else math.radians(heading_deg), tb))
        except (EditRefused, CommandRefused) as err:
            self.say(f"target {event.value.strip()!r} refused: {err.reason}")
        else:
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
