"""Sweep throughput: the same runs serially, on N local processes and on a local Dask cluster.

Run: ``python benchmarks/sweep_speed.py [--runs 16] [--duration 20] [--workers 2]``. Starts its
own ``dask scheduler`` and N ``dask worker`` processes (one thread each) on 127.0.0.1, flies
``--runs`` dry runs of ``profiles/paper-pid.yaml`` (seeds 0..runs-1, ``--duration`` s missions,
no run directories) with :class:`gcs.study.pool.TaskPool` three ways, side by side in one run,
and prints runs/s for each and the cluster's per-run overhead against the local pool:
``dask wall / local wall - 1`` (the same runs on the same number of slots). It also checks
that the three give the same rows (``worker`` aside). Exits 1 if the overhead is 10 % or more.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from functools import partial
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def _cluster(workers: int, d: Path) -> tuple[str, list[subprocess.Popen]]:
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(ROOT), os.environ.get("PYTHONPATH", "")])}
    sf = d / "scheduler.json"
    quiet = {"stdout": subprocess.DEVNULL, "stderr": subprocess.DEVNULL, "env": env, "cwd": d}
    procs = [subprocess.Popen([sys.executable, "-m", "dask", "scheduler", "--host", "127.0.0.1", "--port", "0",
                               "--no-dashboard", "--scheduler-file", str(sf)], **quiet)]
    while not (sf.exists() and sf.stat().st_size):
        time.sleep(0.1)
    addr = json.loads(sf.read_text())["address"]
    for i in range(workers):
        procs.append(subprocess.Popen([sys.executable, "-m", "dask", "worker", addr, "--nthreads", "1",
                                       "--host", "127.0.0.1", "--no-dashboard", "--local-directory",
                                       str(d / f"w{i}")], **quiet))
    from distributed import Client

    with Client(addr, timeout=30) as c:
        c.wait_for_workers(workers, timeout=60)
    return addr, procs


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=16)
    ap.add_argument("--duration", type=float, default=20.0, help="mission length, s")
    ap.add_argument("--workers", type=int, default=2)
    a = ap.parse_args(argv)
    from gcs.profile import load_profile
    from gcs.study.flight import Job, fly_job
    from gcs.study.pool import TaskPool

    path = ROOT / "profiles" / "paper-pid.yaml"
    jobs = [Job(load_profile(path, {"mission.duration_s": a.duration, "sim.seed": s}), s) for s in range(a.runs)]
    task = partial(fly_job, runs_dir=None)
    results = {}
    with tempfile.TemporaryDirectory() as tmp:
        addr, procs = _cluster(a.workers, Path(tmp))
        try:
            for name, kw in (("serial", {"workers": 1}), (f"{a.workers} local processes", {"workers": a.workers}),
                             (f"Dask, {a.workers} workers", {"scheduler": addr})):
                with TaskPool(**kw) as pool:
                    pool.map(task, jobs[: a.workers], progress=False)  # warm: imports, process start
                    t0 = time.perf_counter()
                    out = pool.map(task, jobs, progress=False)
                    results[name] = (time.perf_counter() - t0, out)
        finally:
            for p in procs:
                p.terminate()
            for p in procs:
                p.wait(timeout=15)
    rows = {n: [{k: v for k, v in r.row.items() if k != "worker"} for r in out] for n, (_, out) in results.items()}
    same = all(r == next(iter(rows.values())) for r in rows.values())
    task_s = sum(r.wall_s for r in next(iter(results.values()))[1]) / a.runs
    print(f"{a.runs} dry runs of {a.duration:g} s (paper-pid, 10 Hz); one run alone {task_s:.2f} s")
    for n, (wall, _) in results.items():
        print(f"  {n:<22} {wall:7.2f} s  {a.runs / wall:6.2f} runs/s")
    local = results[f"{a.workers} local processes"][0]
    dask = results[f"Dask, {a.workers} workers"][0]
    overhead = dask / local - 1.0
    print(f"cluster per-run overhead against the local pool: {overhead:+.1%} "
          f"({(dask - local) / a.runs * 1000:+.0f} ms per run); rows identical everywhere: {same}")
    return 0 if overhead < 0.10 and same else 1


if __name__ == "__main__":
    sys.exit(main())
