"""gcs tune on a short mission: reproducible with --seed, a stopped study resumes to the same
trials, tuned.yaml is the start profile with the best trial's gains and a header."""

from __future__ import annotations

import csv
from pathlib import Path

import pytest

from gcs.cli import main
from gcs.profile import load_profile

pytest.importorskip("optuna")

PROFILES = Path(__file__).resolve().parents[2] / "profiles"
FT = str(PROFILES / "paper-smcft-tb5.yaml")
SHORT = ["--set", "mission.duration_s=8", "--workers", "1", "--seed", "3", "--quiet", "--no-plots"]


def _tune(out: Path, trials: int, *extra: str) -> int:
    return main(["tune", FT, "--trials", str(trials), "--out", str(out), *SHORT, *extra])


def _trials(out: Path) -> list[dict]:
    with open(out / "trials.csv", newline="") as fh:
        return list(csv.DictReader(fh))


@pytest.fixture(scope="module")
def study(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("tune") / "a"
    assert _tune(out, 4) == 0
    return out


def test_trial_0_is_the_start_and_tuned_yaml_holds_the_best_trial(study):
    rows = _trials(study)
    assert [int(r["trial"]) for r in rows] == [0, 1, 2, 3]
    start = load_profile(FT)
    assert float(rows[0]["smc.kd.z"]) == start.controller.smc.kd[2]
    assert float(rows[0]["tbg.alpha_c.yaw"]) == start.controller.tbg.alpha_c[5]
    best = min(rows, key=lambda r: (float(r["value"]), int(r["trial"])))
    tuned = load_profile(study / "tuned.yaml")  # what gcs check does
    assert tuned.controller.smc.kd[2] == float(best["smc.kd.z"])
    assert tuned.controller.smc.ki[5] == float(best["smc.ki.yaw"])
    assert tuned.controller.smc.kd[3] == start.controller.smc.kd[3]  # roll is not searched
    assert tuned.mission.duration_s == 8  # --set is kept
    text = (study / "tuned.yaml").read_text()
    assert text.startswith("# Tuned by gcs tune from ")
    head = [line for line in text.splitlines() if line.startswith("#")]
    assert any(line.strip("# ").startswith("gcs tune ") and "--trials 4" in line for line in head)
    assert any("Budget: 4 trials x 1 runs" in line for line in head)
    assert any(line.startswith("# Objective per run: depth_rmse_m / 0.02") for line in head)
    assert any(f"Tuned (trial {best['trial']}): objective {float(best['value']):.4f}" in line for line in head)
    assert main(["check", str(study / "tuned.yaml")]) == 0


def test_same_seed_same_trials(study, tmp_path):
    assert _tune(tmp_path / "b", 4) == 0
    assert _trials(tmp_path / "b") == _trials(study)
    assert _tune(tmp_path / "c", 4, "--seed", "4") == 0  # argparse: the last --seed wins
    assert [r["smc.kd.z"] for r in _trials(tmp_path / "c")][1:] != [r["smc.kd.z"] for r in _trials(study)][1:]


def test_a_stopped_study_resumes_to_the_same_trials(study, tmp_path, capsys):
    out = tmp_path / "r"
    assert _tune(out, 2) == 0
    assert len(_trials(out)) == 2
    assert _tune(out, 4) == 2  # the study is there: not overwritten without --resume
    assert "--resume" in capsys.readouterr().err
    assert _tune(out, 4, "--resume") == 0
    assert _trials(out) == _trials(study)


def test_resume_with_other_options_is_refused(tmp_path, capsys):
    out = tmp_path / "o"
    assert _tune(out, 1) == 0
    assert _tune(out, 2, "--resume", "--objective", "u_weight=2") == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("gcs: error: --resume: the study in") and "\n" not in err
