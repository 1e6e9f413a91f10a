"""Run ``gcs tui --sitl`` in a real terminal (tmux, 100x30) and capture the screen as text.

``python -m gcs.tui.capture [OUT] [--seconds S] [--keys KEYS]`` writes the capture to OUT
(default ``docs/tui.txt``). KEYS are tmux key names sent once the UI is up, e.g.
``"a s"`` to arm and start a mission before the capture. Used by the tmux test too.
Needs tmux (Debian: ``apt-get install -y tmux``).
"""

from __future__ import annotations

import argparse
import contextlib
import os
import shutil
import signal
import subprocess
import sys
import tempfile
import time
import uuid
from pathlib import Path

__all__ = ["tmux_available", "capture_tui"]

#: How long the app has to exit after its terminal went away (it aborts, waits up to
#: MISSION_EXIT_WAIT_S = 10 s for the mission, disarms) before it is killed, wall seconds.
EXIT_AFTER_HANGUP_S = 15.0


def tmux_available() -> bool:
    return shutil.which("tmux") is not None


def _processes_under(pid: int) -> dict[int, str]:
    """``pid`` and its descendants now, each with its /proc start time (a reused pid differs).
    Empty without /proc."""
    parents: dict[int, list[int]] = {}
    started: dict[int, str] = {}
    for stat in Path("/proc").glob("[0-9]*/stat"):
        try:
            fields = stat.read_text().rsplit(")", 1)[1].split()
        except (OSError, IndexError):
            continue  # gone meanwhile
        child = int(stat.parent.name)
        parents.setdefault(int(fields[1]), []).append(child)
        started[child] = fields[19]
    found: dict[int, str] = {}
    todo = [pid]
    while todo:
        p = todo.pop()
        if p in started and p not in found:
            found[p] = started[p]
            todo.extend(parents.get(p, []))
    return found


def _alive(pid: int, started: str) -> bool:
    """The same process (not a reused pid) exists and is not a zombie."""
    try:
        fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
    except (OSError, IndexError):
        return False
    return fields[19] == started and fields[0] != "Z"


def _reap(procs: dict[int, str], wait_s: float) -> list[int]:
    """Give ``procs`` ``wait_s`` to exit, then SIGKILL the ones left; the pids killed."""
    deadline = time.monotonic() + wait_s
    while time.monotonic() < deadline and any(_alive(p, t) for p, t in procs.items()):
        time.sleep(0.1)
    left = [p for p, t in procs.items() if _alive(p, t)]
    for p in left:
        with contextlib.suppress(OSError):
            os.kill(p, signal.SIGKILL)
    return left


def _tmux(socket: str, *args: str, check: bool = False) -> subprocess.CompletedProcess:
    # Our own server (-L): a shared one may have clients that shrink every window.
    return subprocess.run(["tmux", "-L", socket, "-f", "/dev/null", *args], check=check, capture_output=True,
                          text=True, timeout=30)


def capture_tui(
    extra_args: tuple[str, ...] = ("--sitl",),
    *,
    width: int = 100,
    height: int = 30,
    ready_text: str = "connected",
    keys: tuple[str, ...] = (),
    settle_s: float = 3.0,
    guard_s: float = 30.0,
    cwd: str | os.PathLike | None = None,
) -> tuple[str, bool]:
    """Launch the TUI in a detached tmux session, wait for ``ready_text``, send ``keys``,
    wait ``settle_s``, capture the pane, then quit with ``q`` (and ``y`` if it asks).

    Returns
    -------
    (capture, exited) : (str, bool)
        The screen text, and whether the app ended by itself after ``q``.
    """
    name = f"gcs-tui-{uuid.uuid4().hex[:8]}"
    sock = name
    # COLUMNS/LINES inherited from a parent (pytest sets them) would override the pane size
    cmd = f"env -u COLUMNS -u LINES {sys.executable} -m gcs tui {' '.join(extra_args)}; sleep 30"
    where = ["-c", str(cwd)] if cwd else []
    _tmux(sock, "new-session", "-d", "-s", name, "-x", str(width), "-y", str(height), *where, cmd, check=True)
    pane = _tmux(sock, "display-message", "-p", "-t", name, "#{pane_pid}").stdout.strip()
    try:
        _tmux(sock, "set-option", "-t", name, "escape-time", "50")
        deadline = time.monotonic() + guard_s
        screen = ""
        while time.monotonic() < deadline:
            # not checked (nor below): a pane whose app died early is gone after its "sleep 30"
            screen = _tmux(sock, "capture-pane", "-p", "-t", name).stdout
            if ready_text in screen or "Traceback" in screen:
                break
            time.sleep(0.2)
        for k in keys:
            _tmux(sock, "send-keys", "-t", name, k)
            time.sleep(0.5)
        time.sleep(settle_s)
        screen = _tmux(sock, "capture-pane", "-p", "-t", name).stdout
        _tmux(sock, "send-keys", "-t", name, "q")
        time.sleep(1.0)
        if "Quit anyway" in _tmux(sock, "capture-pane", "-p", "-t", name).stdout:
            _tmux(sock, "send-keys", "-t", name, "y")
        exited = False
        deadline = time.monotonic() + 15.0
        retried = False
        while time.monotonic() < deadline:
            if not retried and time.monotonic() > deadline - 12.0:  # q only closed a help screen
                retried = True
                _tmux(sock, "send-keys", "-t", name, "q")
            # the shell's "sleep 30" keeps the pane; the app is gone once its screen is
            after = _tmux(sock, "capture-pane", "-p", "-t", name).stdout
            if "SAFETY" not in after:
                exited = True
                break
            time.sleep(0.2)
        return screen, exited
    finally:
        # the pane's shell and the app under it, noted while the server still holds them
        procs = _processes_under(int(pane)) if pane.isdigit() else {}
        _tmux(sock, "kill-server")  # the server on our own socket, nothing else
        # SIGHUP ends the app (neutral, disarm, exit); one that does not must not outlive us
        killed = _reap(procs, EXIT_AFTER_HANGUP_S)
        if killed:
            print(f"capture: killed {killed}, still running {EXIT_AFTER_HANGUP_S:g} s after the hangup",
                  file=sys.stderr)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("out", nargs="?", default="docs/tui.txt")
    ap.add_argument("--seconds", type=float, default=3.0, help="wait this long after the keys")
    ap.add_argument("--keys", default="", help="tmux key names to send, space separated (e.g. 'a s')")
    ap.add_argument("--profile", default=None, help="default: the shipped tuned-smcft-50hz.yaml (as gcs tui)")
    args = ap.parse_args(argv)
    if not tmux_available():
        print("tmux is not installed", file=sys.stderr)
        return 2
    # absolute (the app runs elsewhere) but not resolved: the path shown is the one given
    extra = ("--sitl",) + (("--profile", str(Path(args.profile).absolute())) if args.profile else ())
    with tempfile.TemporaryDirectory() as tmp:  # the mission's run directory goes there, not here
        screen, exited = capture_tui(extra, keys=tuple(args.keys.split()), settle_s=args.seconds, cwd=tmp)
    Path(args.out).parent.mkdir(parents=True, exist_ok=True)
    Path(args.out).write_text(screen)
    print(f"wrote {args.out} ({len(screen.splitlines())} lines); app exited on q: {exited}")
    return 0 if exited and "Traceback" not in screen else 1


if __name__ == "__main__":
    sys.exit(main())
