"""Pure parts of gcs.report: job planning, labels, the paper's rows, statistics, windows."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from numpy.testing import assert_allclose

from gcs.errors import ReportError
from gcs.profile import load_profile
from gcs.report import paper
from gcs.report.compare import parse_tb_list, plan_jobs
from gcs.report.metrics import axis_metrics, euler_rate, heading_error_deg, mean_std
from gcs.report.runs import find_run_dirs

PROFILES = Path(__file__).resolve().parents[2] / "profiles"
PAPER = [str(PROFILES / n) for n in ("paper-pid.yaml", "paper-asmc.yaml", "paper-smcft-tb5.yaml")]


def test_parse_tb_list():
    assert parse_tb_list("2.5,5, 10,20") == [2.5, 5.0, 10.0, 20.0]
    assert parse_tb_list("5,5") == [5.0]
    assert parse_tb_list(None) is None
    for bad in ("", "2.5,,5", "a", "0", "-1", "inf", "nan"):
        with pytest.raises(ValueError, match="--tb"):
            parse_tb_list(bad)


def test_full_comparison_is_18_runs_with_the_sweep_on_smcft_only():
    jobs = plan_jobs(PAPER, [2.5, 5, 10, 20], seeds=3)
    assert len(jobs) == (1 + 1 + 4) * 3
    assert sorted({(j.controller, j.t_b_s) for j in jobs}, key=str) == sorted(
        {("pid", None), ("asmc", None), ("smcft", 2.5), ("smcft", 5), ("smcft", 10), ("smcft", 20)}, key=str)
    assert {j.seed for j in jobs} == {0, 1, 2}
    assert all(j.profile.controller.t_b_s is None for j in jobs if j.controller != "smcft")
    assert len({j.dir_name for j in jobs}) == 18
    # the worker gets the profile as it will fly, overrides applied
    j = next(j for j in jobs if j.t_b_s == 10 and j.seed == 2)
    assert j.profile.controller.t_b_s == 10 and j.profile.sim.seed == 2
    assert j.profile == load_profile(PAPER[2], overrides={"controller.t_b_s": 10, "sim.seed": 2})


def test_rate_and_duration_overrides_and_no_sweep_keeps_the_profile_tb():
    jobs = plan_jobs([PAPER[2]], None, seeds=1, rate_hz=20, duration_s=30)
    assert len(jobs) == 1 and jobs[0].t_b_s == 5.0
    p = jobs[0].profile
    assert p.loop.rate_hz == 20 and p.mission.duration_s == 30


def test_labels_paper_gains_vs_tuned():
    for path in PAPER:
        assert paper.gain_label(load_profile(path).controller) == paper.LABEL_PAPER
    tuned = load_profile(PROFILES / "tuned-smcft-50hz.yaml")
    assert paper.gain_label(tuned.controller) == paper.LABEL_TUNED
    changed = load_profile(PAPER[0], overrides={"controller.pid.kp.z": 101})
    assert not paper.uses_paper_gains(changed.controller)
    # t_b is a condition, not a gain
    assert paper.uses_paper_gains(load_profile(PAPER[2], overrides={"controller.t_b_s": 10}).controller)


def test_paper_row_only_for_paper_gains_and_tb5():
    assert paper.paper_row("pid", None, True) == {"depth_rmse_cm": 4.07, "yaw_rmse_deg": 6.29, "u_rms": 0.155}
    assert paper.paper_row("asmc", None, True)["u_rms"] == 0.206
    assert paper.paper_row("smcft", 5.0, True)["depth_rmse_cm"] == 1.03
    assert paper.paper_row("smcft", 2.5, True) is None
    assert paper.paper_row("pid", None, False) is None


def test_mean_std_is_the_sample_std():
    st = mean_std([1.0, 2.0, 3.0, None])
    assert st["mean"] == 2.0 and st["n"] == 3 and st["missing"] == 1
    assert_allclose(st["std"], 1.0, rtol=1e-12)  # sqrt(((1-2)^2 + 0 + (3-2)^2) / (3 - 1))
    assert mean_std([4.0])["std"] is None
    assert mean_std([None])["mean"] is None


def test_heading_error_deg():
    # the one wrap (gcs.control.wrap_pi): into (-180, 180], so a half turn is +180
    err = heading_error_deg([358.0, 1.0, 180.0, 0.0, 540.0, 10.0], [0.0, 359.0, 0.0, 180.0, 0.0, 350.0])
    assert_allclose(err, [-2.0, 2.0, 180.0, 180.0, 180.0, 20.0], atol=1e-12)


def test_euler_rate_of_a_ramp_and_of_a_slow_sensor():
    t = np.arange(0, 2, 0.1)
    assert_allclose(euler_rate(t, 0.3 * t)[1:], 0.3, rtol=1e-9)
    held = np.repeat(0.5 * t[::2], 2)  # a sensor at half the loop rate: each value twice
    r = euler_rate(t, held)
    assert_allclose(r[2:], 0.5, rtol=1e-9)  # the slope between new samples, held in between


def test_axis_metrics_closed_forms():
    t = np.arange(0.0, 20.0 + 1e-9, 0.01)
    err = 0.1 * np.cos(2 * np.pi * t / 4.0)  # starts at +0.1, first crosses zero at t = 1 s
    m = axis_metrics(t, err, "pid", 0.0, None, band=0.02)
    assert_allclose(m["rmse_from_s"], 1.0, atol=0.011)
    assert_allclose(m["rmse"], 0.1 / math.sqrt(2), rtol=2e-3)  # 19 s of a full-amplitude cosine
    assert m["convergence_time_s"] is None  # never stays within 2 cm
    m = axis_metrics(t, err * np.exp(-t), "smcft", 0.0, 5.0, band=0.02)
    assert m["rmse_from_s"] == 5.0
    w = t >= 5.0
    assert_allclose(m["rmse"], np.sqrt(np.mean((err * np.exp(-t))[w] ** 2)), rtol=1e-12)
    # |0.1 cos(.) e^-t| <= 0.02 for good once e^-t <= 0.2: t >= ln 5, the last exit before
    assert m["convergence_time_s"] <= math.log(5.0) + 0.01


def test_find_run_dirs(tmp_path):
    run = tmp_path / "runs" / "a"
    run.mkdir(parents=True)
    (run / "profile.yaml").write_text("name: x\n")
    (run / "mission.tlog").write_bytes(b"")
    assert find_run_dirs([run]) == [run]
    assert find_run_dirs([tmp_path]) == [run]  # a report directory: its runs/
    assert find_run_dirs([tmp_path / "runs", run]) == [run]  # no duplicates
    with pytest.raises(ReportError, match="not a run directory"):
        find_run_dirs([run / "profile.yaml"])
    with pytest.raises(ReportError, match="no such directory"):
        find_run_dirs([tmp_path / "nope"])


def test_a_failing_run_is_reported_not_raised(tmp_path, monkeypatch):
    import gcs.runtime.runner
    from gcs.study.flight import Job, fly_job

    def boom(*a, **k):
        raise RuntimeError("the simulator\nfell over")

    monkeypatch.setattr(gcs.runtime.runner, "dry_run", boom)
    r = fly_job(Job(load_profile(PAPER[0])), str(tmp_path))
    assert r.run_dir is None and r.reason is None
    assert r.error == "RuntimeError: the simulator fell over"
    assert r.row["error"] == r.error and r.row["depth_rmse_m"] is None and r.row["end_reason"] is None
