"""This build against a baseline checkout, side by side: dry-run telemetry, dry-run speed, loop latency.

Run: ``python benchmarks/against_baseline.py BASELINE_DIR [--rounds 3] [--profiles P ...] [--seeds 0 1 2]
[--skip-telemetry] [--skip-dry-run] [--skip-latency]``,
where BASELINE_DIR is another checkout of the project (``git worktree add --detach ../base COMMIT``). Prints
figures; asserts nothing. Issue 23's "behaviour unchanged" check: a refactor must leave the dry-run telemetry of
the shipped profiles identical (or say where and by how much it is not) and the speed within 10 %.

Each figure runs both trees in the same process tree, alternating (base, this, base, this, ...) so that a load
on the shared machine falls on both alike, each tree on ``PYTHONPATH`` in a subprocess of its own:

* ``telemetry``: ``gcs dry-run`` of each profile and seed in both trees: whether ``telemetry.csv`` is the same
  (the wall-clock columns left out), else from which row it differs and where each run ended on the vehicle's
  clock; the figures (metrics.json RMSE) side by side, and their spread over the seeds.
* ``dry-run speed``: each tree's own ``benchmarks/dryrun_speed.py --repeat 1`` per round; the CPU seconds per
  run, median over the rounds, and this/base.
* ``loop latency``: each tree's own ``benchmarks/loop_latency.py --rounds 1`` per round; the app's p50 and p99,
  median over the rounds, and this/base (the echo's alike, as the control: it runs no project code).
"""

from __future__ import annotations

import argparse
import csv
import json
import os
import re
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

HERE = Path(__file__).resolve().parents[1]
DEFAULT_PROFILES = ("profiles/tuned-smcft-50hz.yaml", "profiles/tuned-smcft-10hz.yaml", "profiles/fair-pid-10hz.yaml",
                    "profiles/fair-asmc-10hz.yaml")


def _run(tree: Path, argv: list[str], timeout: float = 1800) -> str:
    env = {**os.environ, "PYTHONPATH": str(tree)}
    r = subprocess.run([sys.executable, *argv], cwd=tree, env=env, capture_output=True, text=True, timeout=timeout)
    if r.returncode not in (0, 1) or "Traceback" in r.stderr:
        raise RuntimeError(f"{tree}: {' '.join(argv)}: exit {r.returncode}: {r.stderr.strip()[-400:]}")
    return r.stdout


#: telemetry.csv columns that are wall-clock measurements of this machine, not of the flight
WALL_CLOCK = ("latency_ms", "compute_ms")


def _dry_run(tree: Path, profile: str, seed: int, out: Path) -> Path:
    _run(tree, ["-m", "gcs", "dry-run", profile, "--seed", str(seed), "--quiet", "--out", str(out)])
    (run_dir,) = [p for p in out.iterdir() if p.is_dir()]
    return run_dir


def _rows(path: Path) -> list[dict[str, str]]:
    with path.open(newline="") as f:
        return [{k: v for k, v in r.items() if k not in WALL_CLOCK} for r in csv.DictReader(f)]


def _figures(run: Path) -> tuple[float, float]:
    axes = json.loads((run / "metrics.json").read_text())["axes"]
    return axes["depth"]["rmse_m"] * 100, axes["yaw"]["rmse_deg"]


def _end(run: Path) -> str:
    """The time of the run's last event (the disarm): where the mission's clock fell on the vehicle's."""
    lines = (run / "events.log").read_text().split("\n")
    return next((ln.split()[0] for ln in reversed(lines) if ln.strip()), "?")


def telemetry(base: Path, this: Path, profiles: list[str], seeds: list[int]) -> None:
    print(f"telemetry (gcs dry-run, seeds {', '.join(map(str, seeds))}): base -> this; telemetry.csv compared "
          f"without the wall-clock columns {', '.join(WALL_CLOCK)}")
    for profile in profiles:
        spread: dict[str, list[tuple[float, float]]] = {"base": [], "this": []}
        for seed in seeds:
            with tempfile.TemporaryDirectory() as tmp:
                runs = [_dry_run(tree, profile, seed, Path(tmp) / name) for name, tree in (("base", base),
                                                                                          ("this", this))]
                rows = [_rows(r / "telemetry.csv") for r in runs]
                figs = [_figures(r) for r in runs]
                spread["base"].append(figs[0])
                spread["this"].append(figs[1])
                if rows[0] == rows[1]:
                    verdict = "identical"
                else:
                    n = min(len(rows[0]), len(rows[1]))
                    first = next((i for i in range(n) if rows[0][i] != rows[1][i]), n)
                    verdict = (f"differs from row {first} (t = {rows[0][first].get('t_s', '?')} s); ends at "
                               f"{_end(runs[0])} / {_end(runs[1])} s")
                print(f"  {profile} seed {seed}: {verdict}; depth {figs[0][0]:.3f} -> {figs[1][0]:.3f} cm, "
                      f"heading {figs[0][1]:.3f} -> {figs[1][1]:.3f} deg")
        for name in ("base", "this"):
            d, h = [f[0] for f in spread[name]], [f[1] for f in spread[name]]
            print(f"      {name} over the seeds: depth {min(d):.3f}-{max(d):.3f} cm, "
                  f"heading {min(h):.3f}-{max(h):.3f} deg")


def _number(pattern: str, text: str, group: int = 1) -> float:
    m = re.search(pattern, text, re.M)
    if m is None:
        raise RuntimeError(f"no match for {pattern!r} in:\n{text[-800:]}")
    return float(m.group(group))


def _ratio_table(title: str, figures: dict[str, dict[str, list[float]]]) -> None:
    print(title)
    for what, by_tree in figures.items():
        b, t = statistics.median(by_tree["base"]), statistics.median(by_tree["this"])
        print(f"  {what:34s} base {b:9.4g}  this {t:9.4g}  this/base {t / b:5.3f}  "
              f"(rounds: base {', '.join(f'{x:.4g}' for x in by_tree['base'])}; "
              f"this {', '.join(f'{x:.4g}' for x in by_tree['this'])})")


def speed(base: Path, this: Path, rounds: int, latency: bool, dry_run: bool = True) -> None:
    dry: dict[str, dict[str, list[float]]] = {}
    lat: dict[str, dict[str, list[float]]] = {}
    for _ in range(rounds):
        for name, tree in (("base", base), ("this", this)):
            # each tree's own copy of the benchmark: its timers wrap that tree's classes
            text = _run(tree, ["benchmarks/dryrun_speed.py", "--repeat", "1"]) if dry_run else ""
            for m in re.finditer(r"^(\S+\.yaml): .*?; ([0-9.]+) s CPU:", text, re.M):
                dry.setdefault(f"{Path(m.group(1)).name} CPU s", {"base": [], "this": []})[name].append(
                    float(m.group(2)))
            if latency:
                text = _run(tree, ["benchmarks/loop_latency.py", "--rounds", "1"])
                for client in ("echo", "app sample", "app fixed"):
                    for i, q in enumerate(("p50", "p99")):
                        value = _number(rf"^all\s+{client}\s+([0-9.]+)\s+([0-9.]+)", text, i + 1)
                        lat.setdefault(f"{client} {q} ms", {"base": [], "this": []})[name].append(value)
    if dry_run:
        _ratio_table("dry-run speed (benchmarks/dryrun_speed.py --repeat 1, CPU s of one run)", dry)
    if latency:
        _ratio_table("loop latency (benchmarks/loop_latency.py --rounds 1)", lat)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("baseline", type=Path)
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument("--profiles", nargs="*", default=list(DEFAULT_PROFILES))
    ap.add_argument("--seeds", type=int, nargs="*", default=[0, 1, 2])
    ap.add_argument("--skip-latency", action="store_true")
    ap.add_argument("--skip-telemetry", action="store_true")
    ap.add_argument("--skip-dry-run", action="store_true")
    args = ap.parse_args()
    base = args.baseline.resolve()
    if not (base / "gcs").is_dir():
        ap.error(f"{base}: not a checkout of this project (no gcs/)")
    if not args.skip_telemetry:
        telemetry(base, HERE, args.profiles, args.seeds)
    speed(base, HERE, args.rounds, not args.skip_latency, not args.skip_dry_run)
    return 0


if __name__ == "__main__":
    sys.exit(main())
