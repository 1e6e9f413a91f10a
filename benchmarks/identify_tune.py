"""Dive -> identify -> tune -> fly on the real firmware (issue 24): ArduPilot's own submarine
plant (ArduSub SITL, ``MODEL=vectored``: not this project's physics, not Wu (2018)'s vehicle).

    ARDUSUB_SITL_RUN=.../run.sh python benchmarks/identify_tune.py [--trials 24] [--plant FILE]

1. flies the paper's trajectory with the shipped profile (``profiles/tuned-smcft-50hz.yaml``,
   tuned on Wu's vehicle) on the firmware: the un-tuned figure;
2. flies ``gcs identify --connect`` (the manoeuvre) on a fresh instance and fits it (or takes
   ``--plant``, a plant.yaml from an earlier identification);
3. asks the pre-dive check (``gcs preflight``, on a fresh instance, with the vehicle now
   measured) for the t_b the measured yaw can hold from the firmware's start heading;
4. ``gcs tune`` on the embedded simulator with that plant, from that heading at that t_b,
   across the fit's intervals (the ``--vary`` options identify.md gives);
5. flies the tuned profile on a fresh instance: the tuned figure.

Prints depth RMSE (cm), heading RMSE (deg), the largest errors after t_b and the convergence
times, un-tuned beside tuned, and each step's wall time. Needs a quiet machine (the firmware
runs in real time).
"""

from __future__ import annotations

import argparse
import json
import os
import re
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from tests.firmware.harness import Firmware, fly, gcs, run_script  # noqa: E402

PROFILE = ROOT / "profiles" / "tuned-smcft-50hz.yaml"
MASS_KG = 11.5  # what ArduPilot's submarine plant weighs in the firmware's model (SIM_Submarine)


def figures(run_dir: Path | None) -> dict[str, float]:
    if run_dir is None or not (run_dir / "metrics.json").is_file():
        return {}
    m = json.loads((run_dir / "metrics.json").read_text())
    d, y = m["axes"]["depth"], m["axes"]["yaw"]
    return {"depth_cm": 100 * d["rmse_m"], "yaw_deg": y["rmse_deg"],
            "depth_after_cm": 100 * (d.get("max_abs_error_after_m") or float("nan")),
            "yaw_after_deg": y.get("max_abs_error_after_deg") or float("nan"),
            "depth_conv_s": d.get("convergence_time_s") or float("nan"),
            "yaw_conv_s": y.get("convergence_time_s") or float("nan")}


def on_firmware(profile: Path, out: Path) -> dict[str, float]:
    """Fly ``profile`` on a fresh instance as an operator would: when the pre-dive check refuses
    its t_b on the vehicle's measured yaw, again with the t_b it offers (``--tb``)."""
    extra: tuple[str, ...] = ()
    skipped = 0.0
    for _ in range(2):
        with Firmware(instance=0, plant="vectored") as fw:
            f = fly(profile, fw.url, out, extra=extra, timeout_s=300)
        if f.returncode == 0 or extra:
            break
        offer = re.search(r"choose t_b >= ([0-9.]+) s", f.output)
        refused = re.search(r"start heading: (.*?) \(gcs vehicle forget", f.output)
        if offer is not None:
            print(f"  the check refused t_b on the measured yaw; flying --tb {offer.group(1)}")
            extra = ("--tb", offer.group(1))
        elif refused is not None:  # no t_b offered: the operator's override, said
            print(f"  the check refused ({refused.group(1)[:160]}...); flying --skip-preflight")
            extra, skipped = ("--skip-preflight",), 1.0
        else:
            break
    if f.returncode != 0:
        print(f"  gcs run exited {f.returncode}: {f.output.strip().splitlines()[-1:]}")
    got = figures(f.run_dir)
    got["t_b_s"] = float(extra[1]) if extra[:1] == ("--tb",) else float("nan")
    got["preflight_skipped"] = skipped
    if f.run_dir is not None and (f.run_dir / "telemetry.csv").is_file():
        with open(f.run_dir / "telemetry.csv", encoding="utf-8") as fh:
            fh.readline()
            first = fh.readline().split(",")
        got["start_heading_deg"] = float(first[3]) if len(first) > 3 and first[3] else float("nan")
    return got


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--trials", type=int, default=24)
    ap.add_argument("--plant", default=None, help="skip the identification: this plant.yaml")
    ap.add_argument("--out", default=None, help="keep everything here (default: a temporary directory)")
    ap.add_argument("--firmware", action="store_true", help="(always: marks the docs' block as the firmware's)")
    args = ap.parse_args()
    if run_script() is None:
        print("no firmware: set ARDUSUB_SITL_RUN to the run.sh of an ArduSub SITL build")
        return 2
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(args.out or tmp)
        out.mkdir(parents=True, exist_ok=True)
        # the vehicle measurements (gcs.measured) of this run only: the un-tuned flight comes
        # before any, as on a vehicle never identified; the identification's turn is then
        # the tuned flight's pre-dive check's (a user's own store is left alone)
        os.environ["BLUEROV_GCS_STATE_DIR"] = str(out / "state")
        t0 = time.time()
        before = on_firmware(PROFILE, out / "untuned")
        t_untuned = time.time() - t0
        if args.plant:
            plant = Path(args.plant)
        else:
            t0 = time.time()
            with Firmware(instance=0, plant="vectored") as fw:
                p = gcs(["identify", "--connect", fw.url, "--mass", str(MASS_KG), "--out", str(out / "ident")], 600)
            print("\n".join(line for line in p.stdout.splitlines() if not line.startswith("wrote ")))
            plant = next((out / "ident").glob("*/plant.yaml"))
            print(f"identified in {time.time() - t0:.0f} s")
        md = (plant.parent / "identify.md").read_text() if (plant.parent / "identify.md").is_file() else ""
        varies = [w for line in md.splitlines() if line.startswith("gcs tune")
                  for w in line.split() if w.startswith("sim.vehicle.")]
        start_deg = before.get("start_heading_deg", float("nan"))
        with Firmware(instance=0, plant="vectored") as fw:
            check = gcs(["preflight", "--connect", fw.url, "--profile", str(PROFILE)], 120)
        offer = re.search(r"choose t_b >= ([0-9.]+) s", check.stdout + check.stderr)
        tb = float(offer.group(1)) if offer else None
        print(f"the check on the measured vehicle: t_b {tb if tb else 'as the profile has it'}"
              f" from {start_deg:.0f} deg")
        t0 = time.time()
        cmd = [sys.executable, "-m", "gcs", "tune", str(PROFILE), "--plant", str(plant), "--trials", str(args.trials),
               "--out", str(out / "tune"), "--quiet", "--no-plots"]
        if start_deg == start_deg:  # the firmware's start: the situation the tune is for
            cmd += ["--set", f"sim.initial_yaw_deg={start_deg:.1f}"]
        if tb is not None:
            cmd += ["--set", f"controller.t_b_s={tb:g}"]
        for v in varies:
            cmd += ["--vary", v]
        tune = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True)
        t_tune = time.time() - t0
        if tune.returncode != 0:
            print(tune.stdout[-2000:], tune.stderr[-2000:])
            return 1
        tuned = out / "tune" / "tuned.yaml"
        t0 = time.time()
        after = on_firmware(tuned, out / "tuned")
        t_tuned = time.time() - t0
    print(f"\nArduSub SITL, MODEL=vectored (ArduPilot's plant); paper trajectory, {PROFILE.name}")
    print(f"tune: {args.trials} trials on the identified plant, --vary {' '.join(varies) or '(none)'}: {t_tune:.0f} s")
    print(f"{'figure':<28} {'un-tuned':>10} {'tuned':>10}   target")
    targets = {"depth_cm": "<= 0.5", "yaw_deg": "<= 1.0"}
    for k in ("depth_cm", "yaw_deg", "depth_after_cm", "yaw_after_deg", "depth_conv_s", "yaw_conv_s", "t_b_s",
              "start_heading_deg", "preflight_skipped"):
        print(f"{k:<28} {before.get(k, float('nan')):>10.2f} {after.get(k, float('nan')):>10.2f}   "
              f"{targets.get(k, '')}")
    print(f"(flights {t_untuned:.0f} s and {t_tuned:.0f} s wall)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
