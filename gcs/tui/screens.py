"""Modal screens: confirm quitting while armed, and the key help.

ABORT stays live on top of both (it is an App-level priority binding).
"""

from __future__ import annotations

from textual.app import ComposeResult
from textual.binding import Binding
from textual.containers import Horizontal, Vertical
from textual.screen import ModalScreen
from textual.widgets import Button, Static

__all__ = ["ConfirmQuit", "HelpScreen", "KEYS"]

#: (key, what it does) — the help screen, and the README's key table.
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
    ("p", "type a profile path to load, Enter loads (between missions)"),
    ("c", "connect again (if the vehicle was not found)"),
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
