"""The embedded simulator against the real ArduSub firmware, side by side (issue 21).

Run: ``ARDUSUB_SITL_RUN=~/ardusub-sitl/run.sh python benchmarks/firmware_gap.py
[PROFILE ...] [--seeds 3] [--modes manual_control,rc_override] [--plant json] [--jobs 2]
[--set KEY=VALUE ...]``. Default profiles: every ``profiles/tuned-*.yaml``.

For each profile, output mode and seed 0..N-1 it flies the profile twice in one run:

* **embedded** — ``gcs dry-run PROFILE --seed N`` (the in-process simulator, lock step, the
  profile's ``sim:`` section as shipped);
* **firmware** — ``gcs run PROFILE --connect tcp:...`` against ArduPilot's ArduSub SITL
  (V4.7, stock BlueROV2 settings, ``run.sh``), real time, on this project's physics
  (``--plant json``: ``python -m sitl --json-physics --seed N``, the vehicle powered on
  floating at the surface, as a real one is) or on ArduPilot's own submarine plant
  (``--plant vectored``).

and a third time on the embedded simulator with ArduPilot SITL's barometer noise instead of
the simulator's Bar30 (**emb***: ``sim.depth_noise_m`` set so each published value carries
run.sh's ``SIM_BAR2_RND`` 0.004, uniform: sigma 2.31 mm; the simulator averages its
conversions as ArduSub does, SITL's value is one sample), so the part of the gap that is
SITL's sensor model and the part that is the firmware show apart (ratio*). It prints, per
run, the app's depth and heading RMSE after t_b, the largest error from 1.1 t_b on, whether
the error is inside its band (2 cm / 2 deg) from 1.1 t_b on and whether it limit-cycles
(:mod:`gcs.study.verdict`, the same judge for all); then per profile and mode the means
over seeds, the ratio firmware / embedded per figure, and the issue's
targets: ratio <= 1.5, 50 Hz <= 0.5 cm / 0.3 deg, 10 Hz <= 1.0 cm / 1.5 deg, in band from
1.1 t_b, no limit cycle. Exits 1 if a target is missed (so it can gate), 0 otherwise.

Up to ``--jobs`` firmware instances fly at once (instances 1.., TCP 5770.., UDP 9012..);
real time on a loaded 2-core machine adds jitter, so ``--jobs 1`` is the quiet measurement.
"""

from __future__ import annotations

import argparse
import math
import sys
import tempfile
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from gcs.study.verdict import RunVerdict, judge_run  # noqa: E402
from tests.firmware.harness import Firmware, fly, gcs, run_script  # noqa: E402

RATIO = 1.5  #: firmware / embedded, per figure
#: sigma (m) of one SCALED_PRESSURE2 value on run.sh's SITL: SIM_BAR2_RND 0.004 m, uniform
SITL_BARO_SIGMA_M = 0.004 / math.sqrt(3.0)
TARGET = {50.0: (0.5, 0.3), 10.0: (1.0, 1.5)}  #: loop rate Hz -> (depth cm, heading deg) RMSE ceilings


@dataclass
class Row:
    profile: str
    mode: str
    seed: int
    rate_hz: float
    t_b_s: float
    sim: RunVerdict | None
    fw: RunVerdict | None
    fw_note: str = ""
    sim_sitl_baro: RunVerdict | None = None
    sitl_baro_set: str = ""  #: the --set that gives the embedded Bar30 SITL's noise


def sitl_baro_set(profile: Any) -> str:
    """``sim.depth_noise_m=...`` for one profile: per conversion, so that the mean of the
    conversions the simulator publishes as one value has :data:`SITL_BARO_SIGMA_M`."""
    sens = profile.sim.sensors  # (sitl.params.SensorParams, its defaults where the profile says nothing)
    n = max(1.0, math.floor(sens.depth_rate_hz / sens.depth_publish_rate_hz + 1e-9))
    return f"sim.depth_noise_m={SITL_BARO_SIGMA_M * math.sqrt(n):.5f}"


def _sets(mode: str, extra: list[str]) -> list[str]:
    out = ["--set", f"output.mode={mode}"]
    for kv in extra:
        out += ["--set", kv]
    return out


def embedded(profile: str, mode: str, seed: int, out: Path, extra: list[str]) -> RunVerdict | None:
    before = set(out.iterdir()) if out.exists() else set()
    p = gcs(["dry-run", profile, "--seed", str(seed), "--out", str(out), "--quiet", *_sets(mode, extra)], 600)
    new = sorted(set(out.iterdir()) - before)
    if p.returncode != 0 or not new:
        print(f"  embedded {profile} {mode} s{seed}: exit {p.returncode}: {p.stdout.strip()[-200:]}", flush=True)
        return None
    return judge_run(new[-1])


def firmware(profile: str, mode: str, seed: int, out: Path, plant: str, instance: int,
             extra: list[str]) -> tuple[RunVerdict | None, str]:
    sets = {"output.mode": mode, **dict(kv.split("=", 1) for kv in extra)}
    with Firmware(instance, plant, physics_args=("--seed", str(seed), "--initial-depth", "0")) as fw:
        f = fly(profile, fw.url, out, sets=sets)
    if f.returncode != 0 or f.run_dir is None:
        last = f.output.strip().splitlines()[-1:] or [""]
        return None, f"exit {f.returncode}: {last[0][:160]}"
    return judge_run(f.run_dir), ""


def _cm(v: float) -> float:
    return v * 100.0


def _deg(v: float) -> float:
    return math.degrees(v)


def _f(v: float | None, nd: int = 2) -> str:
    return "  n/a" if v is None or not math.isfinite(v) else f"{v:.{nd}f}"


def _mean(xs: list[float]) -> float:
    return sum(xs) / len(xs) if xs else float("nan")


def report(rows: list[Row]) -> bool:
    """Print the per-run table and the summary; True when every target holds."""
    print(f"{'profile':<22} {'mode':<14} {'seed':>4}  {'emb cm':>6} {'emb deg':>7}  {'fw cm':>6} {'fw deg':>6}"
          f"  {'fw max cm':>9} {'max deg':>7} {'band':>4} {'cycle':<22}")
    for r in rows:
        s, f = r.sim, r.fw
        band = "n/a" if f is None else ("ok" if f.depth.in_band_by(1.1 * f.t_b_s) and
                                        f.yaw.in_band_by(1.1 * f.t_b_s) else "no")
        cyc = "" if f is None else " ".join(f"{n} {a.osc.freq_hz:.2f}Hz" for n, a in (("z", f.depth), ("yaw", f.yaw))
                                             if a.cycle)
        print(f"{r.profile:<22} {r.mode:<14} {r.seed:>4}  {_f(s and _cm(s.depth.rmse)):>6} "
              f"{_f(s and _deg(s.yaw.rmse)):>7}  {_f(f and _cm(f.depth.rmse)):>6} {_f(f and _deg(f.yaw.rmse)):>6}"
              f"  {_f(f and _cm(f.depth.max_after)):>9} {_f(f and _deg(f.yaw.max_after)):>7} {band:>4}"
              f" {cyc or ('-' if f else r.fw_note):<22}")
    ok_all = True
    print()
    print(f"{'profile':<22} {'mode':<14} {'emb cm':>6} {'fw cm':>6} {'ratio':>5}  {'emb deg':>7} {'fw deg':>6}"
          f" {'ratio':>5}  {'emb* cm':>7} {'ratio*':>6}  {'target':<12} result")
    groups: dict[tuple[str, str], list[Row]] = {}
    for r in rows:
        groups.setdefault((r.profile, r.mode), []).append(r)
    for (prof, mode), rs in groups.items():
        flown = [r for r in rs if r.fw is not None and r.sim is not None]
        s_cm = _mean([_cm(r.sim.depth.rmse) for r in flown if r.sim])
        f_cm = _mean([_cm(r.fw.depth.rmse) for r in flown if r.fw])
        s_dg = _mean([_deg(r.sim.yaw.rmse) for r in flown if r.sim])
        f_dg = _mean([_deg(r.fw.yaw.rmse) for r in flown if r.fw])
        rz, ry = f_cm / s_cm if s_cm > 0 else math.nan, f_dg / s_dg if s_dg > 0 else math.nan
        b_cm = _mean([_cm(r.sim_sitl_baro.depth.rmse) for r in flown if r.sim_sitl_baro])
        rb = f_cm / b_cm if b_cm > 0 else math.nan
        cap = TARGET.get(rs[0].rate_hz, (math.inf, math.inf))
        fails = []
        if len(flown) < len(rs):
            fails.append(f"{len(rs) - len(flown)} not flown")
        if not (rz <= RATIO and ry <= RATIO):
            fails.append("ratio")
        if not (f_cm <= cap[0] and f_dg <= cap[1]):
            fails.append("ceiling")
        if any(not (r.fw.depth.in_band_by(1.1 * r.fw.t_b_s) and r.fw.yaw.in_band_by(1.1 * r.fw.t_b_s))
               for r in flown if r.fw):
            fails.append("band")
        if any(r.fw.depth.cycle or r.fw.yaw.cycle for r in flown if r.fw):
            fails.append("cycle")
        ok_all &= not fails
        print(f"{prof:<22} {mode:<14} {_f(s_cm):>6} {_f(f_cm):>6} {_f(rz):>5}  {_f(s_dg):>7} {_f(f_dg):>6}"
              f" {_f(ry):>5}  {_f(b_cm):>7} {_f(rb):>6}  {cap[0]:g}cm/{cap[1]:g}deg  "
              f"{'pass' if not fails else 'FAIL: ' + ', '.join(fails)}")
    return ok_all


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0] if __doc__ else None)
    ap.add_argument("profiles", nargs="*", help="profile YAML files (default: profiles/tuned-*.yaml)")
    ap.add_argument("--seeds", type=int, default=3)
    ap.add_argument("--modes", default="manual_control,rc_override")
    ap.add_argument("--plant", choices=("json", "vectored"), default="json")
    ap.add_argument("--jobs", type=int, default=2, help="firmware instances flying at once")
    ap.add_argument("--set", action="append", default=[], metavar="KEY=VALUE", help="an override for every run")
    ap.add_argument("--out", default=None, help="keep the run directories here (default: a temporary one)")
    a = ap.parse_args(argv)
    if run_script() is None:
        print("firmware_gap: set ARDUSUB_SITL_RUN to the run.sh of an ArduSub SITL build", file=sys.stderr)
        return 2
    profiles = a.profiles or sorted(str(p.relative_to(ROOT)) for p in (ROOT / "profiles").glob("tuned-*.yaml"))
    modes = a.modes.split(",")
    from gcs.profile import load_profile

    base = Path(a.out) if a.out else Path(tempfile.mkdtemp(prefix="firmware-gap-"))
    jobs = [(p, m, s) for p in profiles for m in modes for s in range(a.seeds)]
    rows: dict[tuple[str, str, int], Row] = {}
    for p, m, s in jobs:
        prof = load_profile(ROOT / p)
        rows[(p, m, s)] = Row(Path(p).stem, m, s, float(prof.loop.rate_hz), float(prof.controller.t_b_s or 5.0),
                              None, None, sitl_baro_set=sitl_baro_set(prof))

    def fw_job(i: int) -> None:
        p, m, s = jobs[i]
        v, note = firmware(p, m, s, base / "firmware", a.plant, 1 + i % a.jobs, a.set)
        rows[(p, m, s)].fw, rows[(p, m, s)].fw_note = v, note
        print(f"  firmware {Path(p).stem} {m} s{s}: {'flown' if v else note}", flush=True)

    # the firmware's instances fly in parallel lanes (instance = lane), each lane in order
    with ThreadPoolExecutor(max_workers=a.jobs) as pool:
        lanes = [pool.submit(lambda k=k: [fw_job(i) for i in range(k, len(jobs), a.jobs)]) for k in range(a.jobs)]
        for lane in lanes:
            lane.result()
    for p, m, s in jobs:
        r = rows[(p, m, s)]
        r.sim = embedded(p, m, s, base / "embedded", a.set)
        r.sim_sitl_baro = embedded(p, m, s, base / "embedded-sitl-baro", [*a.set, r.sitl_baro_set])
    print("\nemb*: the embedded simulator with SITL's barometer noise ("
          + ", ".join(sorted({f"{r.profile}: {r.sitl_baro_set}" for r in rows.values()})) + ")")
    print(f"\nplant: {a.plant}; run directories under {base}\n")
    return 0 if report(list(rows.values())) else 1


if __name__ == "__main__":
    sys.exit(main())
