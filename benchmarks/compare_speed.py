"""Speed of the full paper comparison (``gcs compare``): wall time, runs/s, serial vs parallel.

Run: ``python benchmarks/compare_speed.py [--jobs N] [--seeds 3] [--skip-serial]``.
Prints figures; asserts nothing (timings on a shared machine are noisy).

It measures, side by side on the same 18 combinations (paper-pid, paper-asmc,
paper-smcft-tb5 with t_b in {2.5, 5, 10, 20}, 3 seeds, 60 s missions):

1. the whole command, ``gcs compare profiles/paper-*.yaml --tb 2.5,5,10,20 --seeds 3``
   (runs in parallel processes, then the report with its figures), wall time;
2. the runs alone in parallel (``--jobs``, default the CPU count), wall time;
3. the runs alone serially in one process (unless ``--skip-serial``), wall time;

and prints runs/s and the serial/parallel ratio, then the paper's table of the report the
whole command wrote (its ``report.md``, "The paper's table": our figures beside the paper's,
energy included), so the docs' table of the comparison comes from the same run. Output goes
to a temporary directory.
"""

from __future__ import annotations

import argparse
import os
import sys
import tempfile
import time
from pathlib import Path

from compare_tables import DEFAULT_TABLE, table  # benchmarks/ (this script's directory)

ROOT = Path(__file__).resolve().parents[1]
PROFILES = [str(ROOT / "profiles" / n) for n in ("paper-pid.yaml", "paper-asmc.yaml", "paper-smcft-tb5.yaml")]
TBS = [2.5, 5.0, 10.0, 20.0]


def paper_table(out_dir: Path) -> list[str]:
    """The rows of the paper's table in the report ``gcs compare --out out_dir`` wrote (markdown)."""
    report = next(out_dir.glob("compare-*/report.md"), None)
    return ["(no report.md written)"] if report is None else table(report, DEFAULT_TABLE)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--jobs", type=int, default=None, help="parallel processes (default: CPU count)")
    ap.add_argument("--seeds", type=int, default=3)
    ap.add_argument("--skip-serial", action="store_true", help="do not time the serial run")
    args = ap.parse_args(argv)

    from gcs.cli import main as gcs_main
    from gcs.report.compare import plan_jobs, run_jobs

    jobs_n = args.jobs or os.cpu_count() or 1
    load0 = os.getloadavg()[0]
    failures: list[str] = []
    with tempfile.TemporaryDirectory(prefix="compare-speed-") as tmp_name:
        tmp = Path(tmp_name)
        cmd = ["compare", *PROFILES, "--tb", ",".join(f"{t:g}" for t in TBS), "--seeds", str(args.seeds),
               "--jobs", str(jobs_n), "--out", str(tmp / "cmd")]
        t0 = time.perf_counter()
        rc = gcs_main(cmd)
        whole = time.perf_counter() - t0
        table = paper_table(tmp / "cmd")

        jobs = plan_jobs(PROFILES, TBS, args.seeds)
        t0 = time.perf_counter()
        par = run_jobs(jobs, tmp / "par", jobs_n, progress=False)
        t_par = time.perf_counter() - t0
        t_ser = None
        if not args.skip_serial:
            t0 = time.perf_counter()
            ser = run_jobs(jobs, tmp / "ser", 1, progress=False)
            t_ser = time.perf_counter() - t0
            failed = [r for r in ser if r.error]
            if failed:
                failures.append(f"serial: {len(failed)} runs failed: {failed[0].error}")
        failed = [r for r in par if r.error]
        if failed:
            failures.append(f"parallel: {len(failed)} runs failed: {failed[0].error}")
        per_run = sorted(r.wall_s for r in par)

    n = len(jobs)
    print()
    print(f"machine: {os.cpu_count()} CPUs; {n} runs of 60 s missions "
          f"(3 controllers, t_b in {{{', '.join(f'{t:g}' for t in TBS)}}} for SMC-FT, {args.seeds} seeds)")
    w = 52
    print(f"{f'whole command (runs + report + figures), {jobs_n} processes:':<{w}} {whole:6.1f} s wall  "
          f"{n / whole:5.2f} runs/s  (exit {rc}; budget 60 s)")
    print(f"{f'runs only, parallel ({jobs_n} processes):':<{w}} {t_par:6.1f} s wall  {n / t_par:5.2f} runs/s")
    if t_ser is not None:
        print(f"{'runs only, serial (1 process):':<{w}} {t_ser:6.1f} s wall  {n / t_ser:5.2f} runs/s")
        print(f"{'serial / parallel:':<{w}} {t_ser / t_par:6.2f} x")
    print(f"1-min load average before / after: {load0:.2f} / {os.getloadavg()[0]:.2f} "
          f"(other processes on the machine share the {os.cpu_count()} CPUs)")
    for f in failures:
        print(f"FAILED {f}")
    print(f"one run in a worker: median {per_run[len(per_run) // 2]:.2f} s, max {per_run[-1]:.2f} s wall")
    print()
    print("the paper's table of the whole command's report.md:")
    print("\n".join(table))
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
