"""A tune's trials per minute: ``gcs tune`` of the paper's SMC-FT on N local processes.

Run: ``python benchmarks/tune_speed.py [--trials 12] [--workers 2] [--duration 60]``. Tunes
``profiles/paper-smcft-tb5.yaml`` (one seed, no plant variants: one run per trial) into a
temporary directory and prints wall time, CPU time (this process and its workers), trials
per minute and the start and tuned objective. The issue's target is 24 trials on 2 workers
in under ~150 s.
"""

from __future__ import annotations

import argparse
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--trials", type=int, default=12)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--duration", type=float, default=60.0, help="mission length, s")
    a = ap.parse_args(argv)
    from gcs.study.tune import TuneOptions, run_tune

    with tempfile.TemporaryDirectory() as tmp:
        opts = TuneOptions(str(ROOT / "profiles" / "paper-smcft-tb5.yaml"), a.trials, seed=0,
                           sets={"mission.duration_s": a.duration}, workers=a.workers, out_dir=str(Path(tmp) / "t"),
                           plots=False)
        t0 = time.perf_counter()
        res = run_tune(opts, progress=False)
        wall = time.perf_counter() - t0
    print(res.text())
    print(f"{a.trials} trials ({a.duration:g} s missions) on {a.workers} workers: {wall:.1f} s wall, "
          f"{res.cpu_s:.1f} s CPU; {a.trials / wall * 60:.1f} trials/min")
    return 0


if __name__ == "__main__":
    sys.exit(main())
