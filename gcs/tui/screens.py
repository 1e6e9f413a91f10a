"""Modal screens: confirm quitting while armed, the key help, and the preflight checklist.

ABORT stays live on top of all of them (it is an App-level priority binding).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence

from rich.text import Text
from textual.app import ComposeResult
from textual.binding import Binding
from textual.containers import Horizontal, Vertical
from textual.screen import ModalScreen
from textual.widgets import Button, Static

from gcs.preflight import Check, summary

__all__ = ["ConfirmQuit", "HelpScreen", "ChecklistScreen", "KEYS", "checklist_text", "preflight_line"]

#: (key, what it does) — the help screen, and docs/operating.md's key table.
KEYS: tuple[tuple[str, str], ...] = (
    ("Esc / Ctrl+X", "ABORT: neutral, release overrides, disarm (works on every screen)"),
    ("a", "arm (MANUAL, neutral sticks held while no mission flies)"),
    ("z", "disarm (neutral and release first)"),
    ("s", "start a mission with the current profile (t0 = its first step)"),
    ("e", "end the mission (neutral, release, disarm as the profile says)"),
    ("r", "restart the convergence now from the current state with the t_b shown"),
    ("x", "dismiss the orange line saying why the last mission ended"),
    ("1 / 2 / 3", "controller PID / ASMC / SMC-FT (between missions)"),
    ("d", "differentiator: Levant <-> Euler (between missions)"),
    ("b", "type t_b (s), Enter applies; refused values keep the old one"),
    ("g", "type gains or settings: smc.kd.z=150 pid.kp=100 mission.duration_s=30"),
    ("t", "a new target while flying, reached at t_b: depth=0.8 heading=90 tb=5"),
    ("p", "type a profile path to load, Enter loads (between missions)"),
    ("c", "connect again (if the vehicle was not found)"),
    ("i", "identify this vehicle: fly gcs identify's manoeuvre from here, fit it (plant.yaml in its run)"),
    ("k", "the preflight checklist (r in it runs the checks again); a failing check blocks s"),
    ("c in the checklist", "calibrate at the surface, disarmed: zero the depth there (gcs calibrate-surface)"),
    ("?", "this help"),
    ("Ctrl+P", "command palette (every command above by name)"),
    ("q / Ctrl+Q / Ctrl+C", "quit; asks while armed; always leaves the vehicle neutral and disarmed"),
)


class ConfirmQuit(ModalScreen[bool]):
    """"The vehicle is armed: quit anyway?" — yes (y) or no (n)."""

    BINDINGS = [
        Binding("y", "answer(True)", "Yes, quit"),
        Binding("n", "answer(False)", "No, keep flying"),
        Binding("q", "answer(False)", "No", show=False),
    ]

    def compose(self) -> ComposeResult:
        with Vertical(id="confirm-box"):
            yield Static("The vehicle is ARMED.", id="confirm-title")
            yield Static("Quit anyway? It will be sent neutral, released and disarmed first.")
            with Horizontal(id="confirm-buttons"):
                yield Button("Yes, quit (y)", id="yes", variant="error")
                yield Button("No (n)", id="no", variant="primary")

    def on_mount(self) -> None:
        self.query_one("#no", Button).focus()  # Enter on the default answer keeps flying

    def on_button_pressed(self, event: Button.Pressed) -> None:
        self.dismiss(event.button.id == "yes")

    def action_answer(self, yes: bool) -> None:
        self.dismiss(yes)


class HelpScreen(ModalScreen[None]):
    """The keys. Close with ?, q or Enter (Esc is ABORT everywhere)."""

    BINDINGS = [
        Binding("question_mark", "close", "Close"),
        Binding("q", "close", "Close", show=False),
        Binding("enter", "close", "Close", show=False),
    ]

    def compose(self) -> ComposeResult:
        rows = "\n".join(f"{k:>20}  {v}" for k, v in KEYS)
        with Vertical(id="help-box"):
            yield Static("Keys  (close: ? q Enter)", id="help-title")
            yield Static(rows, id="help-keys")

    def action_close(self) -> None:
        self.dismiss(None)


_STYLE = {"ok": "bold green", "warn": "bold yellow", "fail": "bold white on red"}


def checklist_text(checks: Sequence[Check] | None, running: bool) -> Text:
    """One row per check: level, name, what was seen; the action under it (no markup parsed)."""
    if checks is None:
        return Text("checking the vehicle..." if running else "not checked yet (it runs on connect; r runs it)")
    out = Text()
    for c in checks:
        out.append(f"{c.level.upper():<4}", style=_STYLE[c.level])
        out.append(f" {c.name}: {c.seen}\n")
        if c.action:
            out.append(f"      -> {c.action}\n", style="italic")
    out.append(summary(checks) + (" (checking again...)" if running else ""), style="bold")
    return out


def preflight_line(checks: Sequence[Check] | None, running: bool) -> tuple[str, bool]:
    """The main screen's preflight line, and whether it is an alarm (a failing check)."""
    if running:
        return "preflight: checking the vehicle...", False
    if checks is None:
        return "", False
    bad = [c for c in checks if c.level == "fail"]
    if bad:
        return f"PREFLIGHT FAIL — {bad[0].name}: {bad[0].seen} -> {bad[0].action}   (k: checklist)", True
    return f"preflight: {summary(checks)}   (k: checklist)", False


class ChecklistScreen(ModalScreen[None]):
    """The preflight checklist, kept current from ``source()`` -> (checks, running); ``r``
    calls ``rerun()``, ``c`` ``calibrate()`` (the surface calibration). Close with k, q or
    Enter (Esc is ABORT everywhere)."""

    BINDINGS = [
        Binding("r", "rerun", "Run again"),
        Binding("c", "calibrate", "Calibrate at the surface"),
        Binding("k", "close", "Close"),
        Binding("q", "close", "Close", show=False),
        Binding("enter", "close", "Close", show=False),
    ]

    def __init__(self, source: Callable[[], tuple[Sequence[Check] | None, bool]], rerun: Callable[[], object],
                 calibrate: Callable[[], object] | None = None) -> None:
        super().__init__()
        self._source = source
        self._rerun = rerun
        self._calibrate = calibrate

    def compose(self) -> ComposeResult:
        with Vertical(id="checklist-box"):
            yield Static("Preflight checklist  (r: run again; c: calibrate at the surface; close: k q Enter)",
                         id="checklist-title")
            yield Static("", id="checklist-rows")

    def on_mount(self) -> None:
        self.refresh_rows()
        self.set_interval(0.25, self.refresh_rows)

    def refresh_rows(self) -> None:
        checks, running = self._source()
        self.query_one("#checklist-rows", Static).update(checklist_text(checks, running))

    def action_rerun(self) -> None:
        self._rerun()
        self.refresh_rows()

    def action_calibrate(self) -> None:
        if self._calibrate is not None:
            self._calibrate()

    def action_close(self) -> None:
        self.dismiss(None)
