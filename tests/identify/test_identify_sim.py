"""gcs identify end to end on the embedded simulator (issue 24): a hidden plant is identified
from the manoeuvre within 15 % and predicts a held-out run; the command writes an overlay the
profile checks accept; a vehicle much heavier or lighter than the model flies the manoeuvre
inside the envelope and ends neutral and disarmed.

The hidden plants are benchmarks/identify_hidden.py's (its seed 1 here; the benchmark prints 0-4)."""

from __future__ import annotations

import importlib.util
import math
import sys
from pathlib import Path

import numpy as np
import pytest
import yaml

from gcs.cli import main
from gcs.identify.command import manoeuvre_profile
from gcs.profile import load_profile
from gcs.report.runs import read_csv
from gcs.runtime.runner import dry_run

ROOT = Path(__file__).resolve().parents[2]
HOLD = ROOT / "profiles" / "hold-smcft-50hz.yaml"

pytestmark = pytest.mark.slow
#: the benchmark's seed 1 (of 0-4): the worst held-out heading and yaw linear drag there
SEEDS = (1,)


def _bench():
    spec = importlib.util.spec_from_file_location("identify_hidden", ROOT / "benchmarks" / "identify_hidden.py")
    mod = importlib.util.module_from_spec(spec)
    sys.modules["identify_hidden"] = mod
    spec.loader.exec_module(mod)
    return mod


@pytest.fixture(scope="module")
def seeds(tmp_path_factory):
    bench = _bench()
    out = tmp_path_factory.mktemp("hidden")
    return bench, out, [bench.run_seed(seed, False, out / str(seed)) for seed in SEEDS]


def test_a_hidden_plant_is_identified_within_15_percent_and_predicts_a_held_out_run(seeds):
    bench, _, runs = seeds
    for hidden, res, *_ in runs:
        want, got = hidden.truth(per_thrust=True), bench.identified(res, per_thrust=True)
        for name in ("heave inertia", "Z_w", "Z_w|w|", "yaw inertia", "N_r|r|"):
            assert got[name] == pytest.approx(want[name], rel=0.15), (name, hidden)
        # in N: the per-thrust hold times the hidden thrust scale (a user who knows it)
        assert abs(got["net buoyancy"] - want["net buoyancy"]) * hidden.thrust_scale < 1.0
        # the yaw's linear drag is under 5 % of its force: flagged, not claimed
        n_r = res.param("N_r")
        assert "not pinned" in n_r.note or n_r.value == pytest.approx(-want["N_r"], rel=0.15)
        for axis in ("heave", "yaw"):
            assert res.axes[axis].r2_heldout >= 0.95, (axis, hidden)


def test_gcs_identify_writes_an_overlay_the_profile_accepts(seeds, capsys):
    _, out, _ = seeds
    run = next(p for p in sorted((out / str(SEEDS[0])).iterdir()) if p.name.startswith("identify-"))
    code = main(["identify", str(run), "--mass", "11.5"])
    printed = capsys.readouterr().out
    assert "heave: M" in printed and "held-out R²" in printed
    plant = yaml.safe_load((run / "plant.yaml").read_text())
    assert set(plant) == {"sim"} and set(plant["sim"]) == {"vehicle", "thrusters"}
    flat = {f"sim.vehicle.{k}": v for k, v in plant["sim"]["vehicle"].items()}
    scale = plant["sim"]["thrusters"]["thrust_scale"]
    prof = load_profile(HOLD, overrides={**flat, "sim.thrusters.thrust_scale": scale})
    assert prof.sim.vehicle.added_mass[2] < 0 and prof.sim.vehicle.mass == 11.5
    md = (run / "identify.md").read_text()
    assert "could not pin down" in md and "--vary sim.vehicle.drag_scale=" in md
    assert code in (0, 1) and (code == 1) == ("predicts the held-out" in md or "cannot identify" in md)


def test_a_run_directory_without_motion_is_refused_with_its_reason(tmp_path, capsys):
    prof = load_profile(HOLD, overrides={"mission.duration_s": 8.0, "sim.initial_depth_m": 0.6})
    res = dry_run(prof, out_dir=tmp_path)
    assert main(["identify", str(res.run_dir), "--mass", "11.5"]) == 1
    printed = capsys.readouterr().out
    assert "cannot identify" in printed or "nothing to identify" in printed
    assert not (res.run_dir / "plant.yaml").exists() or "not excited" in (res.run_dir / "identify.md").read_text()


@pytest.mark.parametrize("heavier", [True, False])
def test_the_manoeuvre_stays_in_the_envelope_on_a_vehicle_unlike_the_model(tmp_path, heavier):
    over = ({"sim.vehicle.inertia_scale": 1.6, "sim.vehicle.buoyancy_offset_n": -12.0} if heavier else
            {"sim.vehicle.inertia_scale": 0.7, "sim.vehicle.buoyancy_offset_n": 12.0})
    # booted already, at mid-envelope: what the vehicle does before it is armed is not the manoeuvre's
    base = load_profile(HOLD, overrides={**over, "sim.boot_elapsed_s": 30.0, "sim.initial_depth_m": 0.5})
    prof = manoeuvre_profile(base, base.sim.initial_depth_m, math.degrees(base.sim.initial_yaw_rad), steps=3)
    res = dry_run(prof, out_dir=tmp_path)
    s, _ = read_csv(res.run_dir / "telemetry.csv")
    depth = s["depth_m"][np.isfinite(s["depth_m"]) & (s["phase"] == "running")]
    lo, hi = prof.safety.min_depth_m, prof.safety.max_depth_m
    assert depth.min() >= lo and depth.max() <= hi, (depth.min(), depth.max())
    assert res.simulator.armed is False
    assert np.all(np.asarray(res.simulator.sim.pwm_us) == 1500.0)
