"""One widget per panel; each owns its state in one reactive ``view`` and redraws on change.

Styling lives in ``app.tcss``; the widgets only pick words, numbers and a few classes
(``-armed``, ``-alarm``) that the stylesheet colours.
"""

from __future__ import annotations

import math
from collections import deque
from typing import Any

from rich.text import Text
from textual.reactive import reactive
from textual.widget import Widget
from textual.widgets import Static

from gcs.tui.views import ControllerView, LinkView, LoopView, SafetyView, TelemetryView, stream_low

__all__ = ["SafetyBanner", "LinkPanel", "TelemetryPanel", "ControllerPanel", "LoopPanel", "TraceChart",
           "coefficient_bar", "fmt"]


def fmt(x: float | None, spec: str = ".2f", none: str = "-") -> str:
    """A number for a panel; NaN, inf and None show as ``-``."""
    if x is None or not isinstance(x, (int, float)) or not math.isfinite(x):
        return none
    return format(x, spec)


def coefficient_bar(u: float, half_width: int = 12) -> str:
    """A thruster coefficient in [-1, 1] as a bar growing left or right from a centre mark.

    ``half_width`` cells a side, so one cell is 1 / half_width of full thrust.
    """
    if not math.isfinite(u):
        return " " * half_width + "?" + " " * half_width
    u = max(-1.0, min(1.0, u))
    n = int(round(abs(u) * half_width))
    if u >= 0:
        return " " * half_width + "│" + "█" * n + " " * (half_width - n)
    return " " * (half_width - n) + "█" * n + "│" + " " * half_width


class _Panel(Static):
    """A bordered panel whose text is built from its ``view``."""

    TITLE = ""

    def on_mount(self) -> None:
        self.border_title = self.TITLE

    def render(self) -> Text:
        return self.build_text()

    def build_text(self) -> Text:  # pragma: no cover - every panel overrides it
        return Text("")

    @property
    def plain(self) -> str:
        """The panel's text without styling (what the operator reads; tests read it too)."""
        return self.build_text().plain


class SafetyBanner(Static):
    """SAFETY state across the top: one green line when ok, a tall red block otherwise."""

    view: reactive[SafetyView] = reactive(SafetyView(), layout=True)

    def watch_view(self, view: SafetyView) -> None:
        self.set_class(view.alarm, "-alarm")
        self.set_class(not view.alarm, "-ok")

    def render(self) -> Text:
        return Text(self.view.text, justify="center")

    @property
    def plain(self) -> str:
        return self.view.text


class LinkPanel(_Panel):
    TITLE = "Link & vehicle"
    view: reactive[LinkView] = reactive(LinkView())

    def watch_view(self, view: LinkView) -> None:
        self.set_class(view.armed, "-armed")

    def build_text(self) -> Text:
        v = self.view
        t = Text()
        t.append(f"{v.state}\n", style="bold green" if v.connected else "bold yellow")
        t.append(f"{v.transport[:29]}\n", style="dim")
        t.append(f"heartbeat {fmt(v.heartbeat_age_s, '.1f')} s\n")
        t.append("ARMED" if v.armed else "disarmed", style="bold white on red" if v.armed else "bold")
        t.append(f"  mode {v.mode}\n")
        t.append(f"battery {fmt(v.battery_v, '.1f')} V\n")
        t.append(f"rx {fmt(v.rx_rate_hz, '.0f')} msg/s  tx {v.tx}\n")
        t.append(f"bad bytes {v.bad_bytes}  foreign {v.foreign}")
        # seen/asked Hz of the streams the loop asked for, three to a line (29 columns)
        for k, (name, seen, asked) in enumerate(v.streams):
            t.append("\n" if k % 3 == 0 else " ")
            t.append(f"{name} {fmt(seen, '.0f')}/{asked:g}", style="bold red" if stream_low(seen, asked) else "")
        for station in v.stations[:1]:
            t.append(f"\n+ {station}"[:30], style="yellow")  # another station on the link
        if v.other_gcs:
            t.append(f"\nOTHER GCS sending: {v.other_gcs}", style="bold red")
        return t


class TelemetryPanel(_Panel):
    TITLE = "Telemetry vs reference"
    view: reactive[TelemetryView] = reactive(TelemetryView())

    def build_text(self) -> Text:
        v = self.view
        t = Text()
        # 8 + 3 x 7 = 29 columns: the panel's inner width at 100 columns
        t.append(f"{'':8}{'meas':>7}{'ref':>7}{'err':>7}\n", style="bold")
        for label, m, r, e, spec, espec in (
            ("depth m", v.depth_m, v.depth_d_m, v.depth_err_m, "7.3f", "+7.3f"),
            ("head deg", v.heading_deg, v.heading_d_deg, v.heading_err_deg, "7.1f", "+7.1f"),
            ("roll deg", v.roll_deg, v.roll_d_deg, v.roll_err_deg, "7.1f", "+7.1f"),
        ):
            t.append(f"{label:8}{fmt(m, spec):>7}{fmt(r, spec):>7}{fmt(e, espec):>7}\n")
        # the battery voltage the T200 curve is at (29 columns: "thrust model 12.35 V fallback")
        t.append(f"thrust model {fmt(v.model_v, '.2f')} V {v.model_source}\n",
                 style="yellow" if v.model_source == "fallback" else "")
        t.append(f"phase {v.phase}\n", style="bold")
        t.append(f"t {fmt(v.t_s, '.1f')} / {fmt(v.duration_s, 'g')} s\n")
        if math.isfinite(v.depth_err_m):
            ok = abs(v.depth_err_m) < 0.05
            t.append(f"|depth err| {abs(v.depth_err_m) * 100:.1f} cm", style="bold green" if ok else "bold yellow")
        return t


class ControllerPanel(_Panel):
    TITLE = "Controller"
    view: reactive[ControllerView] = reactive(ControllerView())

    def build_text(self) -> Text:
        v = self.view
        t = Text()
        t.append(f"{v.label}", style="bold reverse")
        t.append(f"  t_b {fmt(v.tb_s, 'g')} s  {v.differentiator}  t-t0 {fmt(v.t_since_t0_s, '.1f')} s\n")
        t.append(f"xi {fmt(v.xi, '.3f')}  alpha z {fmt(v.alpha_z, '.2f')} yaw {fmt(v.alpha_yaw, '.2f')}\n")
        t.append(f"S_r z {fmt(v.s_r_z, '+.4f')}  yaw {fmt(v.s_r_yaw, '+.4f')}\n")
        t.append(f"tau z {fmt(v.tau_z_n, '+.1f')} N r {fmt(v.tau_roll_nm, '+.2f')} y {fmt(v.tau_yaw_nm, '+.2f')} Nm\n")
        for i, u in enumerate(v.coefficients):
            t.append(f"T{i + 1} ")
            t.append(coefficient_bar(u, 12), style="cyan" if abs(u) < 0.999 else "bold red")
            t.append(f" {fmt(u, '+.2f')}" + ("\n" if i < 5 else ""))
        return t


class LoopPanel(_Panel):
    TITLE = "Loop"
    view: reactive[LoopView] = reactive(LoopView())

    def build_text(self) -> Text:
        v = self.view
        t = Text()
        t.append(f"rate {fmt(v.rate_hz, '.1f')} Hz (target {fmt(v.target_hz, 'g')})\n")
        t.append(f"latency p50 {fmt(v.latency_p50_ms, '.1f')} ms\n")
        t.append(f"deadline misses {v.deadline_misses}\n", style="bold red" if v.deadline_misses else "")
        t.append(f"steps {v.steps}\n")
        t.append("SATURATED" if v.saturated else "not saturated", style="bold red" if v.saturated else "dim")
        return t


# Braille dots: (column 0/1, row 0..3) -> bit
_DOTS = ((0x01, 0x02, 0x04, 0x40), (0x08, 0x10, 0x20, 0x80))


class TraceChart(Widget):
    """A measured signal and its reference over the last ``window_s`` seconds, in braille.

    Points come from :meth:`add` (mission time, measured, reference); the y range follows
    both series. Measured is drawn bright, the reference dim; where both fall in one cell
    the measured colour wins.
    """

    version: reactive[int] = reactive(0)

    def __init__(self, title: str, unit: str, window_s: float = 30.0, **kwargs: Any) -> None:
        super().__init__(**kwargs)
        self.title = title
        self.unit = unit
        self.window_s = window_s
        self.points: deque[tuple[float, float, float]] = deque()

    def on_mount(self) -> None:
        self.border_title = f"{self.title} {self.unit}  [green]meas[/] [yellow]ref[/]"

    def clear(self) -> None:
        self.points.clear()
        self.version += 1

    def add(self, t_s: float, measured: float, reference: float) -> None:
        if self.points and t_s < self.points[-1][0]:
            self.points.clear()  # a new mission restarts mission time
        self.points.append((t_s, measured, reference))
        while self.points and self.points[0][0] < t_s - self.window_s:
            self.points.popleft()

    def changed(self) -> None:
        """New points are in: redraw, and say the y range in the border."""
        lo, hi = self.y_range()
        self.border_subtitle = f"{lo:.2f}..{hi:.2f}" if self.points else ""
        self.version += 1

    def y_range(self) -> tuple[float, float]:
        ys = [y for p in self.points for y in (p[1], p[2]) if math.isfinite(y)]
        if not ys:
            return (0.0, 1.0)
        lo, hi = min(ys), max(ys)
        pad = max(0.05 * (hi - lo), 1e-3 if self.unit == "m" else 0.1)
        return lo - pad, hi + pad

    def render(self) -> Text:
        w, h = max(1, self.size.width), max(1, self.size.height)
        if not self.points:
            return Text("(no mission yet)", style="dim")
        lo, hi = self.y_range()
        t_end = self.points[-1][0]
        t_start = t_end - self.window_s
        nx, ny = 2 * w, 4 * h
        meas = [[0] * w for _ in range(h)]
        ref = [[0] * w for _ in range(h)]

        def dot(grid: list[list[int]], x: int, y: int) -> None:
            grid[y // 4][x // 2] |= _DOTS[x % 2][y % 4]

        for k, grid in ((1, meas), (2, ref)):
            prev = None
            for p in self.points:
                y = p[k]
                if not math.isfinite(y):
                    prev = None
                    continue
                x = int((p[0] - t_start) / self.window_s * (nx - 1))
                row = int(round((hi - y) / (hi - lo) * (ny - 1)))
                x, row = min(max(x, 0), nx - 1), min(max(row, 0), ny - 1)
                if prev is not None and prev[0] >= x - 1:  # join steep steps with a vertical run
                    for r in range(min(prev[1], row), max(prev[1], row) + 1):
                        dot(grid, x, r)
                else:
                    dot(grid, x, row)
                prev = (x, row)
        out = Text()
        for r in range(h):
            for c in range(w):
                m, f = meas[r][c], ref[r][c]
                if m:
                    out.append(chr(0x2800 + (m | f)), style="bold green")
                elif f:
                    out.append(chr(0x2800 + f), style="yellow")
                else:
                    out.append(" ")
            if r < h - 1:
                out.append("\n")
        return out
