"""How long ``gcs preflight --connect tcp:...`` takes against ``python -m sitl``.

Run: ``python benchmarks/preflight_time.py [--runs 3]``. Starts the standalone simulator
twice (booted, and freshly powered on: its first ~1.75 s send only heartbeats), runs the
real command against each ``--runs`` times, and prints per run the whole process's wall
time (interpreter start, imports, connect, check, print) and the check's own time as the
command reports it (``--json`` duration_s), then the median and the worst. The target is
under 5 s for the whole process. Asserts nothing.
"""

from __future__ import annotations

import argparse
import contextlib
import json
import re
import statistics
import subprocess
import sys
import time
from collections.abc import Iterator
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


@contextlib.contextmanager
def standalone_sitl(*extra: str) -> Iterator[str]:
    """``python -m sitl`` on a free port; yields its ``tcp:127.0.0.1:PORT``."""
    proc = subprocess.Popen([sys.executable, "-m", "sitl", "--listen", "tcp:127.0.0.1:0", *extra], cwd=ROOT,
                            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    try:
        assert proc.stderr is not None
        m = re.search(r"tcp:127\.0\.0\.1:(\d+)", proc.stderr.readline())
        if not m:
            raise SystemExit("the simulator did not say where it listens")
        yield f"tcp:127.0.0.1:{m.group(1)}"
    finally:
        proc.terminate()
        proc.wait(10)


def one(url: str) -> tuple[float, float, int]:
    t0 = time.perf_counter()
    r = subprocess.run([sys.executable, "-m", "gcs", "preflight", "--connect", url, "--json"], capture_output=True,
                       text=True, cwd=ROOT, timeout=60)
    wall = time.perf_counter() - t0
    out = json.loads(r.stdout)
    return wall, float(out["duration_s"]), r.returncode


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--runs", type=int, default=3)
    a = ap.parse_args()
    for label, extra in (("booted", ("--booted",)), ("fresh boot", ())):
        walls, checks = [], []
        with standalone_sitl(*extra) as url:
            for k in range(a.runs):
                wall, check, rc = one(url)
                walls.append(wall)
                checks.append(check)
                print(f"{label:>10} run {k + 1}: process {wall:5.2f} s, check {check:5.2f} s, exit {rc}")
        print(f"{label:>10}: process median {statistics.median(walls):.2f} s, worst {max(walls):.2f} s; "
              f"check median {statistics.median(checks):.2f} s, worst {max(checks):.2f} s")


if __name__ == "__main__":
    main()
