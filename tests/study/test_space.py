"""gcs tune's search space (log ranges around the start gains) and its objective."""

from __future__ import annotations

import math
from pathlib import Path

import pytest

from gcs.errors import UsageError
from gcs.profile import load_profile
from gcs.study.space import WORST, gain_overrides, is_worst, parse_objective, run_score, search_space

PROFILES = Path(__file__).resolve().parents[2] / "profiles"


def _row(**kw):
    row = {"depth_rmse_m": 0.01, "yaw_rmse_deg": 1.0, "u_rms": 0.2, "safety_events": [],
           "end_reason": "mission complete", "limit_cycle": [], "error": None}
    row.update(kw)
    return row


def test_space_is_log_ranges_around_the_start_gains_on_depth_and_heading():
    p = load_profile(PROFILES / "paper-smcft-tb5.yaml")
    space = {g.name: g for g in search_space(p)}
    assert set(space) == {"smc.kd.z", "smc.kd.yaw", "smc.ki.z", "smc.ki.yaw", "tbg.alpha_c.z", "tbg.alpha_c.yaw"}
    kd = space["smc.kd.z"]
    assert kd.start == 100.0 and math.isclose(kd.low * kd.high, kd.start ** 2)
    assert math.isclose(kd.high / kd.start, 30.0) and math.isclose(space["smc.ki.yaw"].high / 0.001, 100.0)
    pid = {g.name for g in search_space(load_profile(PROFILES / "paper-pid.yaml"))}
    assert pid == {f"pid.{k}.{a}" for k in ("kp", "ki", "kd") for a in ("z", "yaw")}


def test_overrides_set_the_searched_gains_and_keep_roll():
    path = PROFILES / "paper-asmc.yaml"  # alpha is one number in this YAML
    p = load_profile(path)
    ov = gain_overrides(p, {"smc.alpha.z": 3.0, "smc.kd.yaw": 0.7})
    q = load_profile(path, overrides=ov)
    assert q.controller.smc.alpha[2] == 3.0 and q.controller.smc.alpha[3] == p.controller.smc.alpha[3]
    assert q.controller.smc.alpha[5] == p.controller.smc.alpha[5]
    assert q.controller.smc.kd[5] == 0.7 and q.controller.smc.kd[3] == p.controller.smc.kd[3]


def test_objective_is_normalised_rmse_plus_weighted_u_rms():
    obj = parse_objective(None)
    assert run_score(_row(), obj) == pytest.approx(0.01 / 0.02 + 1.0 / 2.0 + 0.5 * 0.2)
    obj2 = parse_objective("u_weight=0,depth_norm_m=0.01")
    assert run_score(_row(), obj2) == pytest.approx(1.0 + 0.5)


@pytest.mark.parametrize("bad", [{"limit_cycle": ["depth"]}, {"safety_events": [{"t_s": 3, "state": "x"}]},
                                 {"end_reason": "link lost"}, {"error": "boom"}, {"depth_rmse_m": None}])
def test_a_run_that_does_not_fly_cleanly_scores_worse_than_any_clean_run(bad):
    obj = parse_objective(None)
    clean_but_poor = _row(depth_rmse_m=0.5, yaw_rmse_deg=40.0, u_rms=1.0)
    s = run_score(_row(**bad), obj)
    assert is_worst(s) and s > run_score(clean_but_poor, obj)
    assert not is_worst(run_score(clean_but_poor, obj))
    # among bad runs the less bad still scores lower
    assert run_score(_row(limit_cycle=["yaw"]), obj) < run_score(_row(limit_cycle=["yaw"], depth_rmse_m=0.2), obj)
    assert s <= 2 * WORST


@pytest.mark.parametrize("text", ["u_weight", "speed=1", "u_weight=-1", "depth_norm_m=0", "yaw_norm_deg=abc"])
def test_bad_objective_is_one_line(text):
    with pytest.raises(UsageError, match="--objective"):
        parse_objective(text)
