"""Do the tuned profiles hold on plants unlike the model? (issue 12, item 4)

Run: ``python benchmarks/plant_variation.py [PROFILE ...] [--seeds 3] [--workers 2]
[--set KEY=VALUE ...]``. Default profiles: ``profiles/tuned-smcft-50hz.yaml`` and
``profiles/tuned-smcft-10hz.yaml`` when it exists. Flies each profile in the embedded
(stock) simulator, lock step, seeds 0..N-1, once as shipped and once per plant variation:

=================  ==========================================================
thrust x0.6/x1.5   ``sim.thrusters.thrust_scale`` (thrust per command)
inertia -/+30 %    ``sim.vehicle.inertia_scale`` and ``added_mass_scale`` 0.7 / 1.3
drag x0.5/x2       ``sim.vehicle.drag_scale``
buoyancy -/+5 N    ``sim.vehicle.buoyancy_offset_n``
delay +50 ms       ``sim.sensors.delay_s`` 0.05
battery 12 V       ``sim.battery_v`` 12 (the thrust model follows the voltage reported)
=================  ==========================================================

and prints one table per profile: depth RMSE after t_b (cm, mean and max over seeds),
heading RMSE after t_b (deg, mean and max), the ratio of the mean depth RMSE to the
nominal's, the predefined-time property (``pt``), the limit-cycle verdict and pass/fail.
A variation passes when its mean depth RMSE is within :data:`BOUND` x the nominal and no
seed limit-cycles. Exits 1 if any row fails (so it can gate), 0 otherwise.

The figures are the app's own (``metrics.json``'s): the error of the depth and heading the
app flies on against its reference, RMSE from t_b on (:func:`gcs.runtime.runner.compute_metrics`).

Limit cycle (judged per seed from the run's steps after t_b, on depth and on heading): the
error is detrended by its own 2 s moving mean (the reference's 20 s sinusoid and slow
tracking error go; an oscillation above ~0.5 Hz stays); a limit cycle is called when that
oscillatory part has an RMS above :data:`OSC_RMS` (0.5 cm / 0.5 deg, a quarter of the
2 cm / 2 deg bands) and one spectral line (+-0.1 Hz) holds more than :data:`PEAK_SHARE` of
its power (a periodic oscillation, not broadband sensor noise), or when the axis' demand
sits at its ``controller.tau_limit`` for more than :data:`SAT_SHARE` of the steps.

Predefined time (``pt``): per seed and axis, |e(t0 + t_b/2)| / |e(t0)| within 0.3-0.7 and
|e| inside 2 cm / 2 deg from t_b on (t0 = the controller's start); ``ok`` when all seeds
and both axes hold it, else the first failure.
"""

from __future__ import annotations

import argparse
import math
import sys
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path
from typing import Any

import numpy as np

from gcs.study.limitcycle import OSC_RMS, PEAK_SHARE, oscillation

ROOT = Path(__file__).resolve().parents[1]
DEFAULT_PROFILES = ("profiles/tuned-smcft-50hz.yaml", "profiles/tuned-smcft-10hz.yaml")
BOUND = 2.0  #: a variation's mean depth RMSE may be at most this times the nominal's
SAT_SHARE = 0.05  #: share of steps after t_b at the torque limit to call it a saturated cycle
BAND = {"depth": 0.02, "yaw": math.radians(2.0)}  #: m, rad: the "on the trajectory" bands
Z, YAW = 2, 5

VARIATIONS: tuple[tuple[str, dict[str, Any]], ...] = (
    ("nominal", {}),
    ("thrust x0.6", {"sim.thrusters.thrust_scale": 0.6}),
    ("thrust x1.5", {"sim.thrusters.thrust_scale": 1.5}),
    ("inertia -30%", {"sim.vehicle.inertia_scale": 0.7, "sim.vehicle.added_mass_scale": 0.7}),
    ("inertia +30%", {"sim.vehicle.inertia_scale": 1.3, "sim.vehicle.added_mass_scale": 1.3}),
    ("drag x0.5", {"sim.vehicle.drag_scale": 0.5}),
    ("drag x2", {"sim.vehicle.drag_scale": 2.0}),
    ("buoyancy -5 N", {"sim.vehicle.buoyancy_offset_n": -5.0}),
    ("buoyancy +5 N", {"sim.vehicle.buoyancy_offset_n": 5.0}),
    ("delay +50 ms", {"sim.sensors.delay_s": 0.05}),
    ("battery 12 V", {"sim.battery_v": 12.0}),
)


def _oscillation(t: np.ndarray, err: np.ndarray, dt: float) -> tuple[float, float, float]:
    """(RMS, peak frequency Hz, the peak line's share of power): the app's one detector."""
    o = oscillation(err, dt)
    return o.rms, o.freq_hz, o.share


def fly(path: str, overrides: dict[str, Any], seed: int) -> dict[str, Any]:
    """One dry run; the app's RMSEs after t_b, the predefined-time check and the cycle verdict."""
    import asyncio

    from gcs.profile import load_profile
    from gcs.runtime.runner import dry_run_async

    profile = load_profile(path, overrides)
    taus: list[tuple[float, float]] = []
    result = asyncio.run(dry_run_async(profile, None, seed=seed, on_mission=_tau_probe(taus)))
    m = result.metrics
    h = result.mission.history
    t = np.asarray(h["t"], dtype=float)
    eta = np.asarray(h["eta"], dtype=float)
    eta_d = np.asarray(h["eta_d"], dtype=float)
    t0 = result.mission.t0_controller
    tb = result.mission.plan.tb_s or 0.0
    limit = profile.controller.tau_limit
    out: dict[str, Any] = {"seed": seed, "reason": result.reason, "cycle": [], "pt": []}
    tau = np.asarray(taus, dtype=float).reshape(-1, 2)
    for name, i, col in (("depth", Z, 0), ("yaw", YAW, 1)):
        ax = m["axes"].get(name, {})
        out[name] = ax.get("rmse_m" if name == "depth" else "rmse_deg")
        err = eta[:, i] - eta_d[:, i]
        if i == YAW:
            err = (err + math.pi) % (2 * math.pi) - math.pi
        e0 = float(abs(np.interp(t0, t, err)))
        ehalf = float(abs(np.interp(t0 + tb / 2, t, err)))
        after = t >= t0 + tb - 1e-9
        ratio = ehalf / e0 if e0 > 0 else float("nan")
        if not 0.3 <= ratio <= 0.7:
            out["pt"].append(f"{name} e(tb/2)/e0={ratio:.2f}")
        if after.any() and float(np.max(np.abs(err[after]))) > BAND[name]:
            out["pt"].append(f"{name} out of band after tb")
        dt = float(np.median(np.diff(t))) if t.size > 1 else 0.02
        rms, f_hz, share = _oscillation(t[after], err[after], dt)
        lim = _limit(limit, i)
        sat = 0.0
        if tau.shape[0] == t.size and lim and lim > 0:
            sat = float(np.mean(np.abs(tau[after, col]) >= 0.999 * lim))
        if (rms > OSC_RMS[name] and share > PEAK_SHARE) or sat > SAT_SHARE:
            out["cycle"].append(f"{name} {f_hz:.2f} Hz rms {rms * (100 if i == Z else 180 / math.pi):.2f}"
                                f" sat {sat:.0%}")
        out[f"{name}_osc"] = (rms, f_hz, share, sat)
    return out


def _limit(limit: Any, i: int) -> float | None:
    try:
        return float(limit[i])
    except (TypeError, IndexError, KeyError):
        return None


def _tau_probe(taus: list[tuple[float, float]]) -> Any:
    """An ``on_mission`` hook that adds an observer keeping (tau_z N, tau_yaw N·m) of every step."""
    def observe(rec: Any) -> None:
        taus.append((float(rec.tau_eta[Z]), float(rec.tau_eta[YAW])))

    def hook(mission: Any) -> None:
        mission.observers.append(observe)
    return hook


def _job(args: tuple[str, str, dict[str, Any], int]) -> tuple[str, str, dict[str, Any]]:
    path, label, overrides, seed = args
    return path, label, fly(path, overrides, seed)


def _fmt(v: float | None, nd: int = 2) -> str:
    return "  n/a" if v is None or not math.isfinite(v) else f"{v:.{nd}f}"


def table(path: str, runs: dict[str, list[dict[str, Any]]]) -> tuple[list[str], bool]:
    """The printed rows for one profile and whether every variation passed."""
    shown = Path(path).absolute()
    lines = [f"== {shown.relative_to(ROOT) if shown.is_relative_to(ROOT) else path}",
             f"{'variation':<15} {'depth cm mean':>13} {'max':>6} {'yaw deg mean':>12} {'max':>6}"
             f" {'ratio':>6} {'pt':<4} {'cycle':<5} result",
             "-" * 86]
    nominal = runs.get("nominal", [])
    nom_cm = _mean([r["depth"] for r in nominal]) * 100
    all_ok = True
    for label, _ in VARIATIONS:
        rs = runs.get(label)
        if not rs:
            continue
        d = [r["depth"] for r in rs]
        y = [r["yaw"] for r in rs]
        d_cm = _mean(d) * 100
        ratio = d_cm / nom_cm if nom_cm > 0 else float("nan")
        cycles = [f"s{r['seed']}: {c}" for r in rs for c in r["cycle"]]
        pts = [f"s{r['seed']}: {p}" for r in rs for p in r["pt"]]
        finished = all(r["reason"] == "mission complete" for r in rs)
        ok = finished and not cycles and (label == "nominal" or ratio <= BOUND)
        all_ok &= ok
        lines.append(f"{label:<15} {_fmt(d_cm):>13} {_fmt(_max(d) * 100):>6} {_fmt(_mean(y)):>12}"
                     f" {_fmt(_max(y)):>6} {_fmt(ratio):>6} {'ok' if not pts else 'no':<4}"
                     f" {'yes' if cycles else 'no':<5} {'pass' if ok else 'FAIL'}")
        ends = [f"s{r['seed']}: ended {r['reason']}" for r in rs if r["reason"] != "mission complete"]
        for note in cycles + pts + ends:
            lines.append(f"{'':<17}{note}")
    return lines, all_ok


def _mean(v: list[float | None]) -> float:
    xs = [x for x in v if x is not None]
    return float(np.mean(xs)) if len(xs) == len(v) and xs else float("nan")


def _max(v: list[float | None]) -> float:
    xs = [x for x in v if x is not None]
    return float(np.max(xs)) if len(xs) == len(v) and xs else float("nan")


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0] if __doc__ else None)
    ap.add_argument("profiles", nargs="*", help="profile YAML files (default: the tuned ones)")
    ap.add_argument("--seeds", type=int, default=3, help="seeds 0..N-1 (default 3)")
    ap.add_argument("--workers", type=int, default=2, help="parallel processes (default 2)")
    ap.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                    help="an override applied to every run (YAML value), e.g. output.mode=rc_override")
    ap.add_argument("--only", action="append", default=[], help="fly only these variations (and nominal)")
    a = ap.parse_args(argv)
    import yaml

    extra = {}
    for kv in a.set:
        k, _, v = kv.partition("=")
        extra[k] = yaml.safe_load(v)
    paths = a.profiles or [str(ROOT / p) for p in DEFAULT_PROFILES if (ROOT / p).exists()]
    chosen = [(lbl, ov) for lbl, ov in VARIATIONS if not a.only or lbl == "nominal" or lbl in a.only]
    jobs = [(p, lbl, {**extra, **ov}, s) for p in paths for lbl, ov in chosen for s in range(a.seeds)]
    runs: dict[str, dict[str, list[dict[str, Any]]]] = {p: {} for p in paths}
    with ProcessPoolExecutor(max_workers=max(1, a.workers)) as pool:
        for path, label, r in pool.map(_job, jobs):
            runs[path].setdefault(label, []).append(r)
    ok = True
    for p in paths:
        lines, good = table(p, runs[p])
        ok &= good
        print("\n".join(lines))
        print()
    print(f"bound: mean depth RMSE within {BOUND:g}x nominal, no limit cycle; seeds 0-{a.seeds - 1}"
          + (f"; overrides {extra}" if extra else ""))
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
