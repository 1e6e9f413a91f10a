"""Start the standalone simulator (``python -m sitl``) for tests that talk to it over TCP."""

from __future__ import annotations

import contextlib
import os
import re
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def start_sitl(*extra: str, timeout_s: float = 20.0) -> tuple[subprocess.Popen, int]:
    """``python -m sitl --listen tcp:127.0.0.1:0 EXTRA...``; returns (process, port it bound).

    The port comes from the banner the simulator prints on stderr.
    """
    env = dict(os.environ, PYTHONUNBUFFERED="1")
    proc = subprocess.Popen([sys.executable, "-m", "sitl", "--listen", "tcp:127.0.0.1:0", *extra], cwd=ROOT,
                            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True, env=env)
    line, deadline = "", time.monotonic() + timeout_s
    while time.monotonic() < deadline and "tcp:" not in line:
        line = proc.stderr.readline()
        if not line and proc.poll() is not None:
            break
    m = re.search(r"tcp:127\.0\.0\.1:(\d+)", line)
    if not m:
        proc.kill()
        raise AssertionError(f"the simulator did not say where it listens: {line!r}")
    return proc, int(m.group(1))


@contextlib.contextmanager
def standalone_sitl(*extra: str):
    """Context manager around :func:`start_sitl`; yields the ``tcp:127.0.0.1:PORT`` URL."""
    proc, port = start_sitl(*extra)
    try:
        yield f"tcp:127.0.0.1:{port}"
    finally:
        proc.terminate()
        try:
            proc.wait(10)
        except subprocess.TimeoutExpired:
            proc.kill()
