"""``--plant FILE``: a plant overlay (gcs identify's sim.vehicle / sim.thrusters) flown by dry-run, compare, sweep
and tune, over the profile and under --set; its errors one line naming the plant's file and key; tuned.yaml and the
reports carry it; gcs check reads it."""

from __future__ import annotations

import csv
import dataclasses
import hashlib
import json
from pathlib import Path

import pytest
import yaml

from gcs.cli import main
from gcs.profile import load_plant, load_profile, load_with_plant
from gcs.study.grid import parse_vary, plan_grid
from sitl.params import VehicleParams, effective_vehicle

PROFILES = Path(__file__).resolve().parents[1] / "profiles"
FT = str(PROFILES / "paper-smcft-tb5.yaml")  # sim.vehicle: {}, so its vehicle is VehicleParams()
SHORT = ["--set", "mission.duration_s=8", "--quiet"]
NOMINAL = VehicleParams()
#: heavier in heave than the nominal set: Z_wdot -30 instead of -14.57 kg
HEAVE = [*NOMINAL.added_mass[:2], -30.0, *NOMINAL.added_mass[3:]]

#: the file gcs identify writes (the brief's example): 7 parameters
IDENTIFIED = """\
# identified by gcs identify from runs/ident-20261222-101010 (2026-12-22 10:20 UTC)
sim:
  vehicle:
    mass: 11.5
    weight_n: 112.8
    buoyancy_n: 115.9
    added_mass: [-5.5, -12.7, -18.2, -0.12, -0.12, -0.15]
    linear_damping: [-4.03, -6.22, -6.1, -0.07, -0.07, -0.09]
    quadratic_damping: [-49.8, -59.3, -44.0, -1.55, -1.55, -2.1]
  thrusters:
    thrust_scale: 1.0
"""


def _write(path: Path, text: str) -> str:
    path.write_text(text, encoding="utf-8")
    return str(path)


def _vehicle_plant(path: Path, **values) -> str:
    return _write(path, yaml.safe_dump({"sim": {"vehicle": {k: list(v) if isinstance(v, tuple) else v
                                                            for k, v in values.items()}}}))


def _depth_trace(out: Path, *args: str, profile: str = FT) -> list[str]:
    """The depth column of one dry run's telemetry.csv (the wall-clock columns differ from run to run)."""
    assert main(["dry-run", profile, "--seed", "1", *SHORT, "--out", str(out), *args]) == 0
    (run,) = out.iterdir()
    with open(run / "telemetry.csv", newline="") as fh:
        return [row["depth_m"] for row in csv.DictReader(fh)]


@pytest.fixture(scope="module")
def plants(tmp_path_factory) -> dict[str, str]:
    d = tmp_path_factory.mktemp("plants")
    return {"identified": _write(d / "identified.yaml", IDENTIFIED),
            "heave": _vehicle_plant(d / "heave.yaml", added_mass=HEAVE),
            "nominal": _vehicle_plant(d / "nominal.yaml", **{k: getattr(NOMINAL, k) for k in (
                "mass", "weight_n", "buoyancy_n", "added_mass", "linear_damping", "quadratic_damping")})}


@pytest.fixture(scope="module")
def baseline(tmp_path_factory) -> list[str]:
    return _depth_trace(tmp_path_factory.mktemp("base") / "runs")


def test_load_plant_gives_flat_overrides_and_the_file_hash(plants):
    p = load_plant(plants["identified"])
    assert p.path == plants["identified"]
    assert p.sha256 == hashlib.sha256(Path(plants["identified"]).read_bytes()).hexdigest()
    assert p.overrides == {"sim.vehicle.mass": 11.5, "sim.vehicle.weight_n": 112.8, "sim.vehicle.buoyancy_n": 115.9,
                           "sim.vehicle.added_mass": [-5.5, -12.7, -18.2, -0.12, -0.12, -0.15],
                           "sim.vehicle.linear_damping": [-4.03, -6.22, -6.1, -0.07, -0.07, -0.09],
                           "sim.vehicle.quadratic_damping": [-49.8, -59.3, -44.0, -1.55, -1.55, -2.1],
                           "sim.thrusters.thrust_scale": 1.0}
    assert p.label == f"{p.path} (sha256 {p.sha256[:12]})"
    with pytest.raises(dataclasses.FrozenInstanceError):
        p.path = "x"


def test_a_heavier_heave_changes_what_dry_run_flies(plants, baseline, tmp_path):
    heave = _depth_trace(tmp_path / "heave", "--plant", plants["heave"])
    assert len(heave) == len(baseline) and heave != baseline
    (run,) = (tmp_path / "heave").iterdir()  # the run's profile as flown holds the plant
    assert load_profile(run / "profile.yaml").sim.vehicle.added_mass == tuple(HEAVE)


def test_an_overlay_of_the_nominal_values_flies_the_same_trace(plants, baseline, tmp_path):
    assert _depth_trace(tmp_path / "nominal", "--plant", plants["nominal"]) == baseline


def test_set_wins_over_the_plant(plants, baseline, tmp_path):
    nominal = "[" + ",".join(map(str, NOMINAL.added_mass)) + "]"
    assert _depth_trace(tmp_path / "set", "--plant", plants["heave"],
                        "--set", f"sim.vehicle.added_mass={nominal}") == baseline
    p = load_with_plant(FT, plants["identified"], {"sim.vehicle.mass": 12.0})
    assert p.sim.vehicle.mass == 12.0 and p.sim.vehicle.buoyancy_n == 115.9  # the rest of the plant is kept


def test_the_plant_wins_over_the_profile(plants, tmp_path):
    text = Path(FT).read_text()
    assert "  vehicle: {}" in text
    own = _write(tmp_path / "own.yaml", text.replace("  vehicle: {}", "  vehicle: {mass: 9.0, buoyancy_n: 100.0}"))
    p = load_with_plant(own, plants["identified"])
    assert (p.sim.vehicle.mass, p.sim.vehicle.buoyancy_n) == (11.5, 115.9)
    assert load_with_plant(own, None).sim.vehicle.mass == 9.0


def test_vary_knobs_scale_the_identified_values(plants):
    plant = load_plant(plants["identified"])
    p = load_with_plant(FT, plant, {"sim.vehicle.drag_scale": 1.2})
    assert effective_vehicle(p.sim.vehicle).quadratic_damping == pytest.approx(
        [1.2 * v for v in plant.overrides["sim.vehicle.quadratic_damping"]])
    # a relative --vary value is a factor on the plant's number, not the profile's
    (point,) = plan_grid([FT], [parse_vary("sim.vehicle.buoyancy_n=x0.5")], [0], {}, plant)
    assert point.profile.sim.vehicle.buoyancy_n == pytest.approx(115.9 * 0.5)


BAD = [  # (file text, what the one line must hold after the file name)
    ("sim: {vehicle: [1, 2\n", "line 2: invalid YAML"),
    ("- 1\n- 2\n", "line 1: expected a plant overlay: a mapping with the one key sim, got a list"),
    ("sim:\n  vehicle: {mass: 12}\nmission: {duration_s: 5}\n", "mission: unknown top-level key"),
    ("sim:\n  sensors: {delay_s: 0.1}\n", "sim.sensors: unknown key in a plant overlay"),
    ("sim: 3\n", "sim: expected a mapping with vehicle and/or thrusters, got 3"),
    ("sim:\n  vehicle: [1, 2]\n", "sim.vehicle: expected a mapping"),
    ("sim: {}\n", "sim: expected parameters"),
    ("sim:\n  vehicle:\n    masss: 12\n", "sim.vehicle.masss: unknown key"),
    ("sim:\n  vehicle:\n    mass: -3\n", "sim.vehicle.mass: expected a positive number, got -3 (line 3)"),
    ("sim:\n  vehicle:\n    added_mass: [-1, -2]\n", "sim.vehicle.added_mass: expected a sequence of 6 numbers"),
    ("sim:\n  thrusters:\n    battery_voltage_v: 12\n", "sim.thrusters.battery_voltage_v: write sim.battery_v"),
]


@pytest.mark.parametrize("text, where", BAD, ids=[w.split(":")[0] for _, w in BAD])
def test_a_bad_plant_is_one_line_naming_its_file_and_key(tmp_path, capsys, text, where):
    f = _write(tmp_path / "plant.yaml", text)
    assert main(["dry-run", FT, *SHORT, "--out", str(tmp_path / "runs"), "--plant", f]) == 2
    err = capsys.readouterr().err.strip()
    assert "\n" not in err and err.startswith(f"gcs: error: {f}: {where}"), err
    assert not (tmp_path / "runs").exists()  # nothing flew


@pytest.mark.parametrize("cmd", [
    ["sweep", FT, "--workers", "1"], ["compare", FT, "--jobs", "1"], ["tune", FT, "--trials", "1", "--workers", "1"],
    ["check"]])
def test_every_command_names_the_plant_file_for_a_bad_parameter(tmp_path, capsys, cmd):
    f = _write(tmp_path / "plant.yaml", "sim:\n  vehicle:\n    mass: -3\n")
    argv = [*cmd, f] if cmd == ["check"] else [*cmd, "--plant", f, "--out", str(tmp_path / "out")]
    assert main(argv) == 2
    err = capsys.readouterr().err.strip()
    assert err == f"gcs: error: {f}: sim.vehicle.mass: expected a positive number, got -3 (line 3)"
    assert not (tmp_path / "out").exists()


def test_check_reads_a_plant_overlay(plants, capsys):
    assert main(["check", plants["identified"], FT]) == 0
    out = capsys.readouterr().out.splitlines()
    assert out[0] == f"{plants['identified']}: ok (plant overlay: 7 parameters)"
    assert out[1].startswith(f"{FT}: ok (smcft, ")


def test_the_plant_reaches_sweep_workers_and_its_report(plants, tmp_path):
    out = tmp_path / "sweep"
    assert main(["sweep", FT, "--plant", plants["heave"], *SHORT, "--seeds", "2", "--workers", "2", "--no-plots",
                 "--out", str(out)]) == 0
    plant = load_plant(plants["heave"])
    s = json.loads((out / "summary.json").read_text())
    assert s["plant"] == {"path": plants["heave"], "sha256": plant.sha256, "parameters": 1}
    assert f"Flown for plant: {plant.label}." in (out / "report.md").read_text()
    runs = sorted((out / "runs").iterdir())
    assert len(runs) == 2
    for run in runs:  # flown in the worker processes: the plant travelled inside the validated profile
        assert load_profile(run / "profile.yaml").sim.vehicle.added_mass == tuple(HEAVE)


def test_compare_records_the_plant(plants, tmp_path):
    assert main(["compare", FT, "--plant", plants["heave"], "--duration", "8", "--jobs", "1", "--no-plots",
                 "--out", str(tmp_path)]) == 0
    (cmp,) = tmp_path.iterdir()
    plant = load_plant(plants["heave"])
    md = (cmp / "report.md").read_text()
    assert f"--plant {plants['heave']}" in md and f"Flown for plant: {plant.label}." in md
    assert json.loads((cmp / "summary.json").read_text())["plant"]["sha256"] == plant.sha256
    (run,) = (cmp / "runs").iterdir()
    assert load_profile(run / "profile.yaml").sim.vehicle.added_mass == tuple(HEAVE)


def test_tuned_yaml_carries_the_plant(plants, tmp_path):
    pytest.importorskip("optuna")
    out = tmp_path / "tune"
    tune = ["tune", FT, "--trials", "2", "--seed", "3", "--workers", "1", *SHORT, "--no-plots", "--out", str(out)]
    assert main([*tune, "--plant", plants["identified"]]) == 0
    plant = load_plant(plants["identified"])
    text = (out / "tuned.yaml").read_text()
    head = [line for line in text.splitlines() if line.startswith("#")]
    assert f"# tuned for plant: {plants['identified']} (sha256 {plant.sha256[:12]})" in head
    tuned = load_profile(out / "tuned.yaml")  # no --plant: the sim section holds it
    assert tuned.sim == load_with_plant(FT, plant, {"mission.duration_s": 8}).sim
    assert tuned.sim.vehicle.added_mass[2] == -18.2
    # flying tuned.yaml is flying the plant: adding --plant again changes nothing
    tuned_yaml = str(out / "tuned.yaml")
    assert (_depth_trace(tmp_path / "a", profile=tuned_yaml)
            == _depth_trace(tmp_path / "b", "--plant", plants["identified"], profile=tuned_yaml))
    # a study flown on one plant does not resume on another
    assert main([*tune, "--trials", "3", "--resume", "--plant", plants["heave"]]) == 2
