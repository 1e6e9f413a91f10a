"""Which initial errors can the SMC-FT bring to zero by t_b within the shipped tau_limits?

Run: ``python benchmarks/tb_feasibility.py [--margin 0.8] [--fly | --fly-only]``. Prints, for every
SMC-FT profile in ``profiles/*.yaml`` (its ``controller.tau_limit`` on yaw and z, its
``controller.tbg`` and its reference), on the nominal BlueROV2 of Wu (2018)
(:mod:`gcs.control.feasibility`):

- the largest reachable heading error (deg) and depth error (m, the worse sign) for
  t_b = 2.5, 5, 10, 20 s, for a set point and for the profile's own reference;
- the smallest feasible t_b for a 90 deg and a 180 deg heading error;
- the check's one-line message at the profile's own t_b from 90 deg.

``--fly`` also flies the 50 Hz and the paper SMC-FT profiles in the embedded simulator
(``gcs dry-run``, 20 s, both output modes) from -90 deg and 180 deg of heading error and
prints the measured peak |tau_yaw| before t_b beside the predicted demand, the error at
t_b / 2 and t_b and the largest |error| after t_b; ``--fly-only`` prints that alone.
Asserts nothing.
"""

from __future__ import annotations

import argparse
import csv
import math
import subprocess
import sys
import tempfile
from pathlib import Path

from gcs.control import WU2018_HEAVE, WU2018_YAW, ReferenceBound, check_initial_error, peak_demand
from gcs.control.feasibility import max_reachable_error, min_feasible_tb
from gcs.profile import ConstantRef, Profile, SinusoidRef, load_profile

ROOT = Path(__file__).resolve().parents[1]
TBS = (2.5, 5.0, 10.0, 20.0)
Z, YAW = 2, 5  # DOF indices of controller.tau_limit
FLY = ("tuned-smcft-50hz", "paper-smcft-tb5")
FLY_ERRORS_DEG = (-90.0, 180.0)


def _reference(ref: object, axis: str = "yaw") -> tuple[str, ReferenceBound] | None:
    """The profile's reference on one axis as a bound, or None when this script cannot bound it."""
    if isinstance(ref, SinusoidRef):
        amp = f"{math.degrees(ref.amplitude):.3g}°" if axis == "yaw" else f"{ref.amplitude:.3g} m"
        return f"sinusoid {amp}, {ref.period_s:g} s", ReferenceBound.sinusoid(ref.amplitude, ref.period_s)
    if ref is None or isinstance(ref, ConstantRef):
        return "set point", ReferenceBound()
    return None


def _deg(e_rad: float) -> str:
    return ">180" if e_rad >= math.pi else f"{math.floor(math.degrees(e_rad)):d}"


def _tb(t: float) -> str:
    return "none" if math.isinf(t) else f"{math.ceil(t * 10) / 10:.1f}"


def _rows(name: str, p: Profile, margin: float, notes: list[str]) -> list[str]:
    c = p.controller
    kw = {"alpha0": c.tbg.alpha0, "delta": c.tbg.delta}
    out: list[str] = []
    for axis, idx, model in (("yaw", YAW, WU2018_YAW), ("z", Z, WU2018_HEAVE)):
        if axis not in c.axes:
            continue
        tau = c.tau_limit[idx]
        limit = margin * tau
        refs = [("set point", ReferenceBound())]
        own = _reference(getattr(p.trajectory, axis), axis)
        if own is not None and own[0] != "set point":
            refs.append(own)
        elif own is None:
            notes.append(f"{name}: the {axis} reference ({type(getattr(p.trajectory, axis)).__name__}) is not "
                         "bounded by this script; only the set-point row is shown")
        for label, ref in refs:
            reach = [max_reachable_error(tb, limit, model, reference=ref, **kw) for tb in TBS]
            if axis == "yaw":
                cells = " ".join(f"{_deg(r):>6}" for r in reach)
                need = " ".join(f"{_tb(min_feasible_tb(math.radians(e), limit, model, reference=ref, **kw)):>6}"
                                for e in (90.0, 180.0))
                out.append(f"{name:<22} {c.t_b_s:>5g} {'yaw':<4} {tau:>6g} N·m  {label:<22} {cells}   {need}")
            else:
                cells = " ".join(f"{math.floor(r * 100) / 100:>6.2f}" for r in reach)
                out.append(f"{name:<22} {c.t_b_s:>5g} {'z':<4} {tau:>6g} N    {label:<22} {cells}")
    return out


def table(margin: float) -> str:
    """The feasibility table for every SMC-FT profile in profiles/, as text."""
    head = (f"nominal BlueROV2 (Wu 2018), {margin:.0%} of tau_limit usable; largest reachable |e0| at "
            f"t_b = {' / '.join(f'{t:g}' for t in TBS)} s (deg on yaw, m on z, worse sign), and on yaw the "
            "smallest t_b (s) for 90 / 180 deg")
    cols = (f"{'profile':<22} {'t_b':>5} {'axis':<4} {'limit':>10}  {'reference':<22} "
            + " ".join(f"{t:>6g}" for t in TBS) + f"   {'90°':>6} {'180°':>6}")
    lines = [head, cols, "-" * len(cols)]
    messages: list[str] = []
    notes: list[str] = []
    for path in sorted((ROOT / "profiles").glob("*.yaml")):
        p = load_profile(path)
        c = p.controller
        if c.type != "smcft" or c.t_b_s is None:
            continue
        lines += _rows(path.stem, p, margin, notes)
        if "yaw" in c.axes:
            f = check_initial_error("yaw", math.radians(90.0), c.t_b_s, c.tau_limit[YAW], margin=margin,
                                    alpha0=c.tbg.alpha0, delta=c.tbg.delta)
            messages.append(f"{path.stem}: {f.message}")
    return "\n".join(lines + notes + ["", "the check at each profile's t_b, 90° heading error, set point:"]
                     + messages)


def _wrap_deg(a: float) -> float:
    return (a + 180.0) % 360.0 - 180.0


def fly(out_dir: Path) -> str:
    """Dry-run FLY profiles from FLY_ERRORS_DEG in both output modes; the measured figures, as text."""
    lines = [f"{'profile':<18} {'mode':<15} {'e0':>6} {'e(tb/2)':>8} {'e(tb)':>7} {'max|e|>tb':>10} "
             f"{'peak|tau_yaw|':>14} {'predicted':>10} {'tau_limit':>10}"]
    for name in FLY:
        path = ROOT / "profiles" / f"{name}.yaml"
        p = load_profile(path)
        c = p.controller
        yaw_ref = p.trajectory.yaw
        offset_deg = math.degrees(yaw_ref.offset) if isinstance(yaw_ref, SinusoidRef) else 0.0
        ref = _reference(yaw_ref, "yaw")
        bound = ReferenceBound() if ref is None else ref[1]
        tb = float(c.t_b_s or 0.0)
        for mode in ("manual_control", "rc_override"):
            for e0 in FLY_ERRORS_DEG:
                run = out_dir / f"{name}-{mode}-{e0:g}"
                subprocess.run([sys.executable, "-m", "gcs", "dry-run", str(path), "--quiet", "--out", str(run),
                                "--set", f"sim.initial_yaw_deg={(offset_deg + e0) % 360.0:g}",
                                "--set", "mission.duration_s=20", "--set", f"output.mode={mode}"],
                               check=True, capture_output=True)
                rows = list(csv.DictReader(next(run.glob("*/telemetry.csv")).open()))
                t = [float(r["t_s"]) for r in rows]
                e = [_wrap_deg(float(r["yaw_deg"]) - float(r["yaw_d_deg"])) for r in rows]
                at = {k: next(i for i, ti in enumerate(t) if ti >= k * tb) for k in (0.5, 1.0)}
                after = max(abs(x) for x, ti in zip(e, t, strict=True) if ti >= tb)
                tau = max(abs(float(r["tau_yaw_nm"])) for r, ti in zip(rows, t, strict=True) if ti <= tb)
                pred = peak_demand(math.radians(e[0]), tb, WU2018_YAW, reference=bound, alpha0=c.tbg.alpha0,
                                   delta=c.tbg.delta)
                lines.append(f"{name:<18} {mode:<15} {e[0]:>6.1f} {e[at[0.5]]:>8.1f} {e[at[1.0]]:>7.2f} "
                             f"{after:>10.2f} {tau:>11.2f} N·m {pred:>6.2f} N·m {c.tau_limit[YAW]:>6g} N·m")
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--margin", type=float, default=0.8, help="share of tau_limit the motion may use (0, 1]")
    ap.add_argument("--fly", action="store_true", help="also fly 90/180 deg in the embedded simulator")
    ap.add_argument("--fly-only", action="store_true", help="fly, and print the flown figures alone")
    args = ap.parse_args(argv)
    if not args.fly_only:
        print(table(args.margin))
    if args.fly or args.fly_only:
        with tempfile.TemporaryDirectory() as tmp:
            print("\nmeasured in the embedded simulator (gcs dry-run, seed 0, 20 s), heading error in deg:")
            print(fly(Path(tmp)))
    return 0


if __name__ == "__main__":
    sys.exit(main())
