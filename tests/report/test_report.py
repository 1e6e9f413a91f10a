"""gcs compare / gcs report end to end on a small comparison, checked against independent
recomputations from the run directories' own files.

One small compare (PID and SMC-FT, t_b in {2.5, 5}, one seed, 8 s missions, 2 processes) is
run once per module; every test reads its output.
"""

from __future__ import annotations

import csv
import json
import shutil
import struct
from pathlib import Path

import numpy as np
import pytest
from numpy.testing import assert_allclose

from gcs.cli import main

ROOT = Path(__file__).resolve().parents[2]
PROFILES = ROOT / "profiles"
DURATION_S = 8.0
FIGURES = ("fig08-10-11_tracking.png", "fig12_errors.png", "fig13-14_tbg.png", "fig15_tb_sweep.png",
           "fig16_velocity.png", "fig17_rmse_bars.png", "fig18_thrusters.png")
RUN_FILES = ("telemetry.csv", "mission.tlog", "metrics.json", "profile.yaml", "events.log")


@pytest.fixture(scope="module")
def compare_dir(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("compare")
    rc = main(["compare", str(PROFILES / "paper-pid.yaml"), str(PROFILES / "paper-smcft-tb5.yaml"),
               "--tb", "2.5,5", "--duration", str(DURATION_S), "--jobs", "2", "--out", str(out)])
    assert rc == 0
    (report,) = list(out.glob("compare-*"))
    return report


@pytest.fixture(scope="module")
def summary(compare_dir) -> dict:
    return json.loads((compare_dir / "summary.json").read_text())


# -- an independent reading of a run directory (csv module and plain numpy only) -------------

def _read_csv(path: Path) -> dict[str, np.ndarray]:
    with open(path, newline="") as fh:
        rows = list(csv.DictReader(fh))
    cols = ["t_s", "depth_m", "depth_d_m", "yaw_deg", "yaw_d_deg", "power_w"] + [f"u{i}" for i in range(1, 7)]
    return {c: np.array([float(r[c]) if r[c] != "" else np.nan for r in rows]) for c in cols}


def _window_start(t, err, controller, tb):
    if controller == "smcft":
        return tb
    sign0 = np.sign(err[0])
    idx = np.nonzero(np.sign(err) != sign0)[0]
    return None if idx.size == 0 else t[idx[0]]


def _rmse_after(t, err, t_from):
    if t_from is None:
        return None
    w = err[t >= t_from - 1e-6]
    return float(np.sqrt(np.mean(w ** 2))) if w.size else None


def independent_metrics(run_dir: Path) -> dict:
    """depth RMSE (cm), yaw RMSE (deg), u_rms, energy (J) straight from telemetry.csv."""
    import yaml

    prof = yaml.safe_load((run_dir / "profile.yaml").read_text())
    ctype = prof["controller"]["type"]
    tb = prof["controller"].get("t_b_s")
    rate = float(prof["loop"]["rate_hz"])
    d = _read_csv(run_dir / "telemetry.csv")
    t = d["t_s"]
    ez = d["depth_m"] - d["depth_d_m"]
    epsi = (d["yaw_deg"] - d["yaw_d_deg"] + 180.0) % 360.0 - 180.0
    u = np.column_stack([d[f"u{i}"] for i in range(1, 7)])
    dz = _rmse_after(t, ez, _window_start(t, ez, ctype, tb))
    dpsi = _rmse_after(t, epsi, _window_start(t, epsi, ctype, tb))
    return {
        "depth_rmse_cm": None if dz is None else dz * 100.0,
        "yaw_rmse_deg": dpsi,
        "u_rms": float(np.sqrt(np.mean(u ** 2))),
        "energy_j": float(np.sum(d["power_w"]) / rate),
        "controller": ctype,
        "t_b_s": tb,
    }


def _run_dirs(compare_dir: Path) -> list[Path]:
    return sorted(p for p in (compare_dir / "runs").iterdir() if p.is_dir())


# -- tests ------------------------------------------------------------------------------------

def test_every_file_is_written(compare_dir, summary):
    assert (compare_dir / "report.md").stat().st_size > 1000
    runs = _run_dirs(compare_dir)
    assert [p.name for p in runs] == ["paper-pid_seed0", "paper-smcft-tb5_tb2.5_seed0", "paper-smcft-tb5_tb5_seed0"]
    for r in runs:
        for f in RUN_FILES:
            assert (r / f).is_file(), f"{r.name}/{f} missing"
    assert len(summary["groups"]) == 3
    assert len(summary["runs"]) == 3
    assert summary["failures"] == []
    md = (compare_dir / "report.md").read_text()
    for heading in ("## The paper's table", "## Convergence time against t_b", "## Energy", "## Figures",
                    "**Conditions:** 10 Hz control loop; 8 s missions"):
        assert heading in md
    assert "paper gains, read as SI" in md
    # the paper's own PID and SMC-FT (t_b = 5 s) figures stand beside ours; the 2.5 s row has none
    pid_row = next(line for line in md.splitlines() if line.startswith("| PID | paper-pid"))
    assert "| 4.07 |" in pid_row and "| 6.29 |" in pid_row and "| 0.155 |" in pid_row
    ft_row = "| SMC-FT | paper-smcft-tb5 | paper gains, read as SI |"
    ft5 = next(line for line in md.splitlines() if line.startswith(f"{ft_row} 5 |"))
    assert "| 1.03 |" in ft5 and "| 2.72 |" in ft5 and "| 0.101 |" in ft5
    ft25 = next(line for line in md.splitlines() if line.startswith(f"{ft_row} 2.5 |"))
    assert "1.03" not in ft25


def test_table_equals_metrics_recomputed_from_csv(compare_dir, summary):
    by_dir = {Path(r["run_dir"]).name: r for r in summary["runs"]}
    groups = {(g["controller"], g["t_b_s"]): g for g in summary["groups"]}
    for run_dir in _run_dirs(compare_dir):
        ind = independent_metrics(run_dir)
        ours = by_dir[run_dir.name]
        assert ours["source"] == "telemetry.csv"
        for k in ("depth_rmse_cm", "yaw_rmse_deg", "u_rms", "energy_j"):
            assert ind[k] is not None, (run_dir.name, k)
            assert_allclose(ours[k], ind[k], rtol=1e-9, err_msg=f"{run_dir.name} {k}")
        # one seed: the group's mean is the run's value, no spread
        g = groups[(ind["controller"], ind["t_b_s"] if ind["controller"] == "smcft" else None)]
        for k in ("depth_rmse_cm", "yaw_rmse_deg", "u_rms", "energy_j"):
            assert_allclose(g[k]["mean"], ind[k], rtol=1e-9)
            assert g[k]["std"] is None and g[k]["n"] == 1


def test_table_agrees_with_metrics_json(compare_dir, summary):
    """The report never reads metrics.json, yet agrees with it up to the CSV's 6 digits."""
    by_dir = {Path(r["run_dir"]).name: r for r in summary["runs"]}
    for run_dir in _run_dirs(compare_dir):
        m = json.loads((run_dir / "metrics.json").read_text())
        ours = by_dir[run_dir.name]
        assert_allclose(ours["depth_rmse_cm"], m["axes"]["depth"]["rmse_m"] * 100.0, atol=1e-3)
        assert_allclose(ours["yaw_rmse_deg"], m["axes"]["yaw"]["rmse_deg"], atol=1e-3)
        assert_allclose(ours["u_rms"], m["u_rms"], rtol=1e-5)
        assert_allclose(ours["energy_j"], m["energy_j"], rtol=1e-5)
        assert_allclose(ours["depth"]["rmse_from_s"], m["axes"]["depth"]["rmse_from_s"], atol=1e-6)
        for axis in ("depth", "yaw"):
            a, b = ours[axis]["convergence_time_s"], m["axes"][axis]["convergence_time_s"]
            assert (a is None) == (b is None)
            if a is not None:
                assert_allclose(a, b, atol=1e-6)


def test_markdown_rows_show_the_summary_numbers(compare_dir, summary):
    md = (compare_dir / "report.md").read_text().splitlines()
    for g in summary["groups"]:
        name = {"pid": "PID", "asmc": "asymptotic SMC", "smcft": "SMC-FT"}[g["controller"]]
        tb = "—" if g["t_b_s"] is None else f"{g['t_b_s']:g}"
        row = next(line for line in md if line.startswith(f"| {name} | {g['profile']} | {g['label']} | {tb} |"))
        cells = [c.strip() for c in row.strip("|").split("|")]
        assert cells[5] == f"{g['depth_rmse_cm']['mean']:.2f}"
        assert cells[7] == f"{g['yaw_rmse_deg']['mean']:.2f}"
        assert cells[9] == f"{g['u_rms']['mean']:.3f}"
        assert cells[11] == f"{g['energy_j']['mean']:.0f}"


def test_report_rebuilt_from_tlog_alone(compare_dir, summary, tmp_path):
    """Delete telemetry.csv in a copy: the numbers come back from mission.tlog.

    Tolerances: depth and heading are the very samples the mission used (float32 on the
    wire vs 6 digits in the CSV): 1e-3 cm, 1e-3 deg. u_rms and energy come from
    SERVO_OUTPUT_RAW (integer microseconds, one step late, on the vehicle's own
    schedule) instead of the allocator's coefficients: 2 % and 3 %.
    """
    runs = tmp_path / "runs"
    shutil.copytree(compare_dir / "runs", runs)
    for p in runs.glob("*/telemetry.csv"):
        p.unlink()
    out = tmp_path / "from-tlog"
    assert main(["report", str(runs), "--out", str(out), "--no-plots"]) == 0
    tl = json.loads((out / "summary.json").read_text())
    assert all(r["source"] == "mission.tlog" for r in tl["runs"])
    assert "mission.tlog (3 runs)" in (out / "report.md").read_text()
    ref = {Path(r["run_dir"]).name: r for r in summary["runs"]}
    for r in tl["runs"]:
        c = ref[Path(r["run_dir"]).name]
        assert_allclose(r["depth_rmse_cm"], c["depth_rmse_cm"], atol=1e-3)
        assert_allclose(r["yaw_rmse_deg"], c["yaw_rmse_deg"], atol=1e-3)
        assert_allclose(r["u_rms"], c["u_rms"], rtol=0.02)
        assert_allclose(r["energy_j"], c["energy_j"], rtol=0.03)
        assert_allclose(r["depth"]["rmse_from_s"], c["depth"]["rmse_from_s"], atol=1e-4)
        assert_allclose(r["duration_s"], c["duration_s"], atol=1e-4)


def test_tlog_samples_match_the_csv_step_by_step(compare_dir):
    from gcs.report.runs import load_run

    d = compare_dir / "runs" / "paper-smcft-tb5_tb5_seed0"
    a, b = load_run(d, prefer="csv"), load_run(d, prefer="tlog")
    assert b.source == "mission.tlog"
    assert a.series["t_s"].shape == b.series["t_s"].shape == (int(DURATION_S * 10) + 1,)
    assert_allclose(b.series["t_s"], a.series["t_s"], atol=1e-5)
    assert_allclose(b.series["depth_m"], a.series["depth_m"], atol=1e-5)
    assert_allclose(b.series["depth_d_m"], a.series["depth_d_m"], atol=1e-5)
    dyaw = (b.series["yaw_deg"] - a.series["yaw_deg"] + 180) % 360 - 180
    assert np.max(np.abs(dyaw)) < 1e-3


def test_tlog_reads_the_same_as_a_library_without_an_entry_point(compare_dir):
    """read_tlog in a fresh process that never ran `gcs` (nothing pinned MAVLink 2) gives
    the samples it gives here."""
    import os
    import subprocess
    import sys

    from gcs.report.runs import load_run

    d = compare_dir / "runs" / "paper-smcft-tb5_tb5_seed0"
    env = {k: v for k, v in os.environ.items() if k not in ("MAVLINK20", "MAVLINK_DIALECT")}
    env["PYTHONPATH"] = str(ROOT)
    code = ("import sys, json; from gcs.report.runs import load_run; r = load_run(sys.argv[1], prefer='tlog'); "
            "print(json.dumps([r.source, r.series['depth_m'].tolist(), r.u.shape[0]]))")
    r = subprocess.run([sys.executable, "-c", code, str(d)], capture_output=True, text=True, env=env, timeout=60)
    assert r.returncode == 0, r.stderr
    source, depth, n_u = json.loads(r.stdout)
    here = load_run(d, prefer="tlog")
    assert source == "mission.tlog" and n_u == here.u.shape[0] > 0
    assert_allclose(depth, here.series["depth_m"], atol=0)


def _png_size(path: Path) -> tuple[int, int]:
    data = path.read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n", f"{path.name}: not a PNG signature"
    length, kind = struct.unpack(">I4s", data[8:16])
    assert kind == b"IHDR" and length == 13
    return struct.unpack(">II", data[16:24])


def test_figures_are_valid_pngs(compare_dir, summary):
    pytest.importorskip("matplotlib")
    fig_dir = compare_dir / "figures"
    assert sorted(p.name for p in fig_dir.glob("*.png")) == sorted(FIGURES)
    md = (compare_dir / "report.md").read_text()
    for name in FIGURES:
        p = fig_dir / name
        w, h = _png_size(p)
        assert w >= 400 and h >= 300, (name, w, h)
        assert p.stat().st_size > 5000, name
        assert f"(figures/{name})" in md
    assert summary["figures"] == [f"figures/{n}" for n in FIGURES]


def test_report_on_a_non_run_dir_exits_2_with_one_line(tmp_path, capsys):
    (tmp_path / "notes.txt").write_text("not a run")
    assert main(["report", str(tmp_path)]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("gcs: error: ") and "not a run directory" in err
    assert len(err.splitlines()) == 1
    assert main(["report", str(tmp_path / "missing")]) == 2
    assert len(capsys.readouterr().err.strip().splitlines()) == 1


def test_report_without_matplotlib_says_so(compare_dir, tmp_path, monkeypatch, capsys):
    from gcs.report import figures
    from gcs.report.build import build_report
    from gcs.report.runs import load_run

    monkeypatch.setattr(figures, "available", lambda: False)
    runs = [load_run(d) for d in _run_dirs(compare_dir)]
    md = build_report(runs, tmp_path / "nofig")
    assert "matplotlib is not installed" in md.read_text()
    assert "matplotlib is not installed" in capsys.readouterr().err
    assert not (tmp_path / "nofig" / "figures").exists()


def test_compare_rejects_bad_arguments_with_one_line(tmp_path, capsys):
    pid = str(PROFILES / "paper-pid.yaml")
    ft = str(PROFILES / "paper-smcft-tb5.yaml")
    for argv in (["compare", pid, "--tb", "2.5,x"], ["compare", pid, "--seeds", "0"],
                 ["compare", str(tmp_path / "nope.yaml")], ["compare", ft, "--tb", "20", "--duration", "8"]):
        assert main(argv + ["--out", str(tmp_path)]) == 2, argv
        err = capsys.readouterr().err.strip()
        assert err.startswith("gcs: error: ") and len(err.splitlines()) == 1, err
    assert not list(tmp_path.glob("compare-*"))  # nothing ran


def test_convergence_table_lists_each_tb(compare_dir):
    md = (compare_dir / "report.md").read_text()
    sec = md.split("## Convergence time against t_b")[1].split("## Energy")[0]
    rows = [line for line in sec.splitlines() if line.startswith("| paper-smcft-tb5 |")]
    assert [r.split("|")[3].strip() for r in rows] == ["2.5", "5"]
