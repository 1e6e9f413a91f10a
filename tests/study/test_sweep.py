"""gcs sweep end to end: the grid x seeds flown in parallel; summary.json, report.md and run
directories; the same rows serially, on two local processes and on a Dask cluster."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from gcs.cli import main
from gcs.profile import load_profile
from gcs.study.flight import ROW_NUMBERS

PROFILES = Path(__file__).resolve().parents[2] / "profiles"
PID = str(PROFILES / "paper-pid.yaml")
ARGS = ["--vary", "output.mode=manual_control,rc_override", "--seeds", "2", "--set", "mission.duration_s=12",
        "--quiet"]


def _sweep(out: Path, *extra: str) -> dict:
    assert main(["sweep", PID, *ARGS, "--out", str(out), *extra]) == 0
    return json.loads((out / "summary.json").read_text())


def _numbers(summary: dict) -> list[dict]:
    """Everything of each row but who ran it."""
    return [{k: v for k, v in r.items() if k != "worker"} for r in summary["runs"]]


@pytest.fixture(scope="module")
def local(tmp_path_factory) -> tuple[Path, dict]:
    out = tmp_path_factory.mktemp("sweep") / "local"
    return out, _sweep(out, "--workers", "2")


def test_sweep_writes_rows_report_and_run_dirs(local):
    out, s = local
    rows = s["runs"]
    assert len(rows) == 4  # 2 modes x 2 seeds
    assert [(r["params"]["output.mode"], r["seed"]) for r in rows] == [
        ("manual_control", 0), ("manual_control", 1), ("rc_override", 0), ("rc_override", 1)]
    for r in rows:
        assert set(ROW_NUMBERS) | {"params", "seed", "worker", "run_dir", "profile"} <= set(r)
        assert r["end_reason"] == "mission complete" and r["error"] is None
        run = out / r["run_dir"]
        assert (run / "telemetry.csv").is_file() and (run / "profile.yaml").is_file()
        metrics = json.loads((run / "metrics.json").read_text())  # the row is the run's own metrics
        rmse = metrics["axes"]["depth"]["rmse_m"]  # None: no window after convergence in 12 s
        assert r["depth_rmse_m"] == (None if rmse is None else pytest.approx(rmse, rel=1e-12))
        assert r["u_rms"] == pytest.approx(metrics["u_rms"], rel=1e-12)
        flown = load_profile(run / "profile.yaml")
        assert flown.output.mode == r["params"]["output.mode"] and flown.sim.seed == r["seed"]
    assert s["command"].startswith("gcs sweep ") and "--vary output.mode=manual_control,rc_override" in s["command"]
    assert s["versions"]["gcs"] and s["versions"]["numpy"]
    # two seeds give different noise, so different numbers
    assert rows[0]["depth_rmse_m"] != rows[1]["depth_rmse_m"]


def test_report_has_one_row_per_combination_with_mean_and_sd(local):
    out, s = local
    groups = s["groups"]
    assert [g["params"]["output.mode"] for g in groups] == ["manual_control", "rc_override"]
    md = (out / "report.md").read_text()
    for g, rows in zip(groups, (s["runs"][:2], s["runs"][2:]), strict=True):
        vals = [r["u_rms"] for r in rows]
        assert g["u_rms"]["mean"] == pytest.approx(sum(vals) / 2)
        assert g["u_rms"]["std"] == pytest.approx(abs(vals[0] - vals[1]) / 2 ** 0.5)
        line = next(x for x in md.splitlines() if x.startswith(f"| output.mode={g['params']['output.mode']} |"))
        assert f"{g['u_rms']['mean']:.3f} ± {g['u_rms']['std']:.3f}" in line
    assert (out / "figures" / "sweep.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_same_rows_serially_as_on_two_processes(local, tmp_path):
    _, s = local
    serial = _sweep(tmp_path / "serial", "--workers", "1")
    assert _numbers(serial) == _numbers(s)
    assert len({r["worker"] for r in serial["runs"]}) == 1
    assert len({r["worker"] for r in s["runs"]}) == 2


def test_same_rows_on_a_dask_cluster_spread_over_both_workers(local, tmp_path, dask_cluster):
    _, s = local
    dask = _sweep(tmp_path / "dask", "--scheduler", dask_cluster)
    assert _numbers(dask) == _numbers(s)
    workers = {r["worker"] for r in dask["runs"]}
    assert len(workers) == 2 and all(w.startswith("tcp://127.0.0.1:") for w in workers)
    assert dask["where"].startswith(f"Dask cluster at {dask_cluster}")
    # the workers wrote the run directories (same machine: this sweep's runs/)
    assert all((tmp_path / "dask" / r["run_dir"] / "telemetry.csv").is_file() for r in dask["runs"])


def test_unreachable_scheduler_is_one_line(tmp_path, capsys):
    assert main(["sweep", PID, "--scheduler", "tcp://127.0.0.1:9", "--out", str(tmp_path / "x"), "--quiet"]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("gcs: error: --scheduler tcp://127.0.0.1:9: cannot connect") and "\n" not in err
