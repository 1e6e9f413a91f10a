"""What the TUI sets up before Textual starts, importable without Textual: the profile it
(and ``gcs preflight``) starts from when none is given, and where log records go."""

from __future__ import annotations

import contextlib
import logging
from collections import deque
from collections.abc import Iterator
from importlib import resources
from pathlib import Path

from gcs.profile import Profile, load_profile

__all__ = ["DEFAULT_PROFILE", "default_profile", "logging_into"]

#: The profile the TUI starts from when none is given: shipped in the package
#: (gcs/data/profiles; ``profiles/tuned-smcft-50hz.yaml`` in the source tree links to it).
DEFAULT_PROFILE = "tuned-smcft-50hz.yaml"


def default_profile(path: str | Path | None = None) -> Profile:
    """``path``, else the shipped :data:`DEFAULT_PROFILE` (package data, whatever the cwd).

    Raises
    ------
    ProfileError
        The given file is not a valid profile.
    """
    if path is not None:
        return load_profile(path)
    shipped = resources.files("gcs").joinpath("data", "profiles", DEFAULT_PROFILE)
    with resources.as_file(shipped) as file:
        return load_profile(file)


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
