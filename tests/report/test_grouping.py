"""gcs report groups runs by every profile value that differs between them and names those
values in the row: a MANUAL_CONTROL run and an RC-override run of one profile are two rows."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from gcs.cli import main
from gcs.profile import load_profile
from gcs.report.build import report_from_dirs
from gcs.report.grouping import differing_keys, flat_values

PROFILES = Path(__file__).resolve().parents[2] / "profiles"
FT = str(PROFILES / "paper-smcft-tb5.yaml")


@pytest.fixture(scope="module")
def runs(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("modes")
    for mode in ("manual_control", "rc_override"):
        for seed in ("0", "1"):
            assert main(["dry-run", FT, "--set", "mission.duration_s=8", "--set", f"output.mode={mode}",
                         "--seed", seed, "--set", f"sim.seed={seed}", "--out", str(out / mode), "--quiet"]) == 0
    return out


def test_the_two_output_modes_are_two_rows_each_over_its_seeds(runs, tmp_path):
    groups, md = report_from_dirs([runs / "manual_control", runs / "rc_override"], tmp_path / "rep", plots=False)
    assert [g.profile_name for g in groups] == ["paper-smcft-tb5 [output.mode=manual_control]",
                                                "paper-smcft-tb5 [output.mode=rc_override]"]
    for g, mode in zip(groups, ("manual_control", "rc_override"), strict=True):
        assert len(g.runs) == 2 and {r.profile.output.mode for r in g.runs} == {mode}
        assert sorted(r.seed for r in g.runs) == [0, 1]  # seeds are the replicate, not a split
    text = md.read_text()
    assert "| paper-smcft-tb5 [output.mode=rc_override] |" in text
    summary = json.loads((tmp_path / "rep" / "summary.json").read_text())
    assert [g["distinct"] for g in summary["groups"]] == [{"output.mode": "manual_control"},
                                                          {"output.mode": "rc_override"}]


def test_runs_that_differ_only_in_seed_stay_one_row(runs, tmp_path):
    groups, _ = report_from_dirs([runs / "rc_override"], tmp_path / "rep", plots=False)
    assert len(groups) == 1 and groups[0].profile_name == "paper-smcft-tb5" and len(groups[0].runs) == 2


def test_differing_keys_sees_nested_values_and_ignores_seed_and_logging():
    a = load_profile(FT)
    b = load_profile(FT, overrides={"sim.seed": 4, "logging.dir": "elsewhere", "sim.vehicle.mass": 9.0,
                                    "controller.smc.kd.yaw": 0.2})
    assert differing_keys([flat_values(a), flat_values(b)]) == ["controller.smc.kd.yaw", "sim.vehicle.mass"]
    assert differing_keys([flat_values(a), flat_values(a)]) == []
