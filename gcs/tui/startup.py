"""What the TUI sets up around Textual, importable without Textual: the profile it (and
``gcs preflight``) starts from when none is given, where log records go, and what becomes
of the terminal's file descriptors once it hangs up."""

from __future__ import annotations

import asyncio
import contextlib
import logging
import os
import signal
from collections import deque
from collections.abc import Callable, Iterator, Mapping
from importlib import resources
from pathlib import Path
from typing import Any

from gcs.profile import Profile, load_profile

__all__ = ["DEFAULT_PROFILE", "default_profile", "logging_into", "terminal_fds", "detach_hung_up", "on_hangup"]

#: The profile the TUI starts from when none is given: shipped in the package
#: (gcs/data/profiles; ``profiles/hold-smcft-50hz.yaml`` in the source tree links to it): hold
#: depth and heading where the vehicle is, the pilot drives (issue 22), until the operator ends it.
DEFAULT_PROFILE = "hold-smcft-50hz.yaml"


def default_profile(path: str | Path | None = None, overrides: Mapping[str, Any] | None = None) -> Profile:
    """``path``, else the shipped :data:`DEFAULT_PROFILE` (package data, whatever the cwd),
    with ``overrides`` (``--set``) applied as :func:`load_profile` takes them.

    Raises
    ------
    ProfileError
        The given file is not a valid profile.
    """
    if path is not None:
        return load_profile(path, overrides=overrides)
    shipped = resources.files("gcs").joinpath("data", "profiles", DEFAULT_PROFILE)
    with resources.as_file(shipped) as file:
        return load_profile(file, overrides=overrides)


class _ToApp(logging.Handler):
    """Log records go to the app's status line instead of the terminal the TUI draws on."""

    def __init__(self, sink: deque[str]) -> None:
        super().__init__(logging.WARNING)
        self.sink = sink

    def emit(self, record: logging.LogRecord) -> None:
        # a deque append: safe from any thread; the 4 Hz refresh shows it
        self.sink.append(f"{record.levelname.lower()}: {record.getMessage()}")


@contextlib.contextmanager
def logging_into(sink: deque[str]) -> Iterator[None]:
    """WARNING+ records of the app's loggers (``gcs.*``) go to ``sink`` while the TUI runs.

    One handler on the app's own ``gcs`` logger, which stops passing records up to the root
    (whose stderr handler would write over the screen) and is restored afterwards; the root
    logger's handlers are never touched.
    """
    app_log = logging.getLogger("gcs")
    handler = _ToApp(sink)
    propagate = app_log.propagate
    app_log.addHandler(handler)
    app_log.propagate = False
    try:
        yield
    finally:
        app_log.removeHandler(handler)
        app_log.propagate = propagate


def terminal_fds() -> tuple[int, ...]:
    """Which of stdout and stderr (Textual draws on stderr) are a terminal now; call it before
    Textual starts. Stdin is left out: a hung-up terminal reads as end of file, which cannot block."""
    return tuple(fd for fd in (1, 2) if os.isatty(fd))


def detach_hung_up(fds: tuple[int, ...]) -> tuple[int, ...]:
    """Point each of ``fds`` that has stopped being a terminal at /dev/null; the fds moved.

    A terminal that hung up answers every write with EIO (and ``isatty`` with False): Textual's
    output thread dies on the first one, and the app's next writes then fill its bounded queue
    and block the event loop for good. Writes to /dev/null cannot fail. A terminal still there
    (a ``kill -HUP`` from elsewhere) is left alone, so Textual restores it on the way out.
    Only system calls: safe in a signal handler.
    """
    moved = tuple(fd for fd in fds if not os.isatty(fd))
    if moved:
        null = os.open(os.devnull, os.O_RDWR)
        try:
            for fd in moved:
                os.dup2(null, fd)
        finally:
            os.close(null)
    return moved


@contextlib.contextmanager
def on_hangup(loop: asyncio.AbstractEventLoop, leave: Callable[[str], None]) -> Iterator[None]:
    """While in the block, SIGHUP detaches a hung-up terminal at once, then calls
    ``leave("SIGHUP")`` on ``loop``. Enter it before Textual starts (it notes the terminal).

    At once: a Python signal handler, run in the main thread, not a callback queued on the
    loop, which would come after Textual's SIGCONT handler and after whatever writes fill its
    queue. The session leader gets SIGCONT with SIGHUP (Linux's tty hangup) and Textual's
    handler then starts a new output thread, which would die on its first write like the old
    one; handlers run in signal-number order, so the fds are on /dev/null (see
    :func:`detach_hung_up`) before it. Sending SIGCONT ourselves gets that new thread when the
    kernel did not (not the session leader) and the old one died before this ran.
    """
    ttys = terminal_fds()

    def handler(_signum: int, _frame: object) -> None:
        if detach_hung_up(ttys):
            os.kill(os.getpid(), signal.SIGCONT)
        loop.call_soon_threadsafe(leave, "SIGHUP")

    before = signal.signal(signal.SIGHUP, handler)
    try:
        yield
    finally:
        signal.signal(signal.SIGHUP, before)  # no handler left pointing at a closed loop
