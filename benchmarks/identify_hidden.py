"""``gcs identify`` against a hidden plant (issue 24): the embedded simulator flies a vehicle
whose added mass, damping and thrust scale are each drawn in [0.6, 1.4] x nominal and whose
net buoyancy is moved by up to +-4 N (seeded); the manoeuvre is flown, the heave and yaw are
fitted with the dry mass given, and each identified number is set beside the hidden one.

    python benchmarks/identify_hidden.py [--seeds 5] [--thrust-scale-known]

Prints, per seed and parameter, the hidden and identified values and the error (%; N for the
net buoyancy), and the R² of depth and heading predicted on a held-out run (the paper's
sinusoids on the same plant, another seed) from the fit. Without ``--thrust-scale-known`` the
comparison is per unit of thrust (what the data determine, gcs.identify.fit's notes); with
it, the physical parameters at the hidden thrust scale, as a user who measured it would get.
"""

from __future__ import annotations

import argparse
import sys
import tempfile
from dataclasses import dataclass
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from gcs.identify.command import manoeuvre_profile  # noqa: E402
from gcs.identify.data import load_flight  # noqa: E402
from gcs.identify.fit import CHUNK_S, MIN_DEPTH_M, Identified, heldout_r2, identify  # noqa: E402
from gcs.profile import load_profile  # noqa: E402
from gcs.runtime.runner import dry_run  # noqa: E402
from sitl.params import VehicleParams  # noqa: E402

HOLD = ROOT / "profiles" / "hold-smcft-50hz.yaml"
#: the held-out run: the paper's sinusoids (depth 0.25 m, heading 30 deg, 20 s) on the same
#: hidden plant, another seed: a flight the fit never saw, of another shape
HELD_OUT = ROOT / "profiles" / "tuned-smcft-50hz.yaml"
HELD_OUT_S = 40.0


@dataclass(frozen=True)
class Hidden:
    """One hidden plant: the knobs (each on the nominal BlueROV2 of sitl.params)."""

    added_mass_scale: float
    drag_scale: float
    thrust_scale: float
    buoyancy_offset_n: float

    @classmethod
    def draw(cls, seed: int) -> Hidden:
        r = np.random.default_rng(1000 + seed)
        a, d, s = (float(x) for x in r.uniform(0.6, 1.4, 3))
        return cls(round(a, 3), round(d, 3), round(s, 3), round(float(r.uniform(-4.0, 4.0)), 2))

    def overrides(self) -> dict[str, float]:
        return {"sim.vehicle.added_mass_scale": self.added_mass_scale, "sim.vehicle.drag_scale": self.drag_scale,
                "sim.thrusters.thrust_scale": self.thrust_scale,
                "sim.vehicle.buoyancy_offset_n": self.buoyancy_offset_n}

    def truth(self, per_thrust: bool) -> dict[str, float]:
        """The hidden numbers under the names :func:`compare` uses (per unit of thrust or physical)."""
        v, s = VehicleParams(), (self.thrust_scale if per_thrust else 1.0)
        a, k = self.added_mass_scale, self.drag_scale
        net = v.buoyancy_n + self.buoyancy_offset_n - v.weight_n
        return {"heave inertia": (v.mass - a * v.added_mass[2]) / s, "Z_w": -k * v.linear_damping[2] / s,
                "Z_w|w|": -k * v.quadratic_damping[2] / s, "net buoyancy": net / s,
                "yaw inertia": (v.inertia_kg_m2[2] - a * v.added_mass[5]) / s, "N_r": -k * v.linear_damping[5] / s,
                "N_r|r|": -k * v.quadratic_damping[5] / s}


def identified(res: Identified, per_thrust: bool) -> dict[str, float]:
    """The same names from a fit: per unit of thrust, or physical at the thrust scale used."""
    out: dict[str, float] = {}
    s = 1.0 if per_thrust else res.thrust_scale
    for axis, prefix, lin, quad in (("heave", "heave", "Z_w", "Z_w|w|"), ("yaw", "yaw", "N_r", "N_r|r|")):
        f = res.axes[axis].fit
        if f is None:
            continue
        m = f.model
        out[f"{prefix} inertia"] = s * m.inertia
        out[lin], out[quad] = s * m.linear_damping, s * m.quadratic_damping
        if axis == "heave":
            out["net buoyancy"] = s * m.hold
    return out


def run_seed(seed: int, known_scale: bool, out: Path) -> tuple[Hidden, Identified, float, float]:
    """Fly the manoeuvre and the held-out run on seed's hidden plant: the fit, and its held-out
    R² of depth and heading at a 10-s horizon (the fit's own is at CHUNK_S)."""
    hidden = Hidden.draw(seed)
    base = load_profile(HOLD, overrides={**hidden.overrides(), "sim.seed": seed})
    prof = manoeuvre_profile(base, base.sim.initial_depth_m, float(np.degrees(base.sim.initial_yaw_rad)), 1.0)
    res = dry_run(prof, out_dir=out, seed=seed)
    held = dry_run(load_profile(HELD_OUT, overrides={**hidden.overrides(), "mission.duration_s": HELD_OUT_S}),
                   out_dir=out, seed=100 + seed)
    assert res.run_dir is not None and held.run_dir is not None, (res.reason, held.reason)
    test = load_flight(held.run_dir)
    fit = identify(load_flight(res.run_dir), VehicleParams().mass,
                   thrust_scale=hidden.thrust_scale if known_scale else None, heldout=test)
    test = test.only(test.depth_m > MIN_DEPTH_M)
    r10 = [heldout_r2(a.fit, test, name, 10.0)[0] if a.fit is not None else float("nan")
           for name, a in fit.axes.items()]
    return hidden, fit, r10[0], r10[1]


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--seeds", type=int, default=5)
    ap.add_argument("--thrust-scale-known", action="store_true")
    args = ap.parse_args()
    per = not args.thrust_scale_known
    print(f"{'seed':>4} {'parameter':<14} {'hidden':>9} {'identified':>11} {'error':>8}   plant")
    with tempfile.TemporaryDirectory() as tmp:
        for seed in range(args.seeds):
            hidden, res, *r10 = run_seed(seed, args.thrust_scale_known, Path(tmp))
            t, got = hidden.truth(per), identified(res, per)
            for name, want in t.items():
                have = got.get(name, float("nan"))
                err = f"{have - want:+.2f} N" if name == "net buoyancy" else f"{100 * (have - want) / want:+.1f} %"
                print(f"{seed:>4} {name:<14} {want:>9.4g} {have:>11.4g} {err:>8}   {hidden}")
            for (axis, r), r2_10 in zip(res.axes.items(), r10, strict=True):
                print(f"{seed:>4} {axis + ' R²':<14} {'':>9} {r.r2_heldout or float('nan'):>11.3f}   "
                      f"held out, {CHUNK_S:g}-s horizon ({r2_10:.3f} at 10 s)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
