"""A new depth or heading while a hold flies, reached at t_b (issue 22 item 2)."""

from __future__ import annotations

import asyncio
import math
import re
from pathlib import Path

import numpy as np
import pytest

from gcs.profile import load_profile
from gcs.report.runs import read_csv
from gcs.runtime.runner import dry_run_async
from gcs.runtime.targets import DEFAULT_RAMP_S, target_command

ROOT = Path(__file__).resolve().parents[2]
HOLD = ROOT / "profiles/hold-smcft-50hz.yaml"
AT_S = 10.0  #: mission time the target is given


def _hold(**over):
    return load_profile(HOLD, overrides={"mission.duration_s": 25.0, "sim.boot_elapsed_s": 30.0, **over})


def _fly(prof, tmp_path, depth=None, heading_deg=None, tb=None):
    said = []

    def on_mission(m):
        def give(rec):
            if not said and rec.t_s >= AT_S:
                said.append(m.set_target(depth, None if heading_deg is None else math.radians(heading_deg), tb))
        m.observers.append(give)

    res = asyncio.run(dry_run_async(prof, tmp_path, on_mission=on_mission))
    assert res.reason == "mission complete"
    s, _ = read_csv(res.run_dir / "telemetry.csv")
    events = (res.run_dir / "events.log").read_text()
    t0 = float(re.search(r"convergence restarted at t = ([0-9.]+) s", events).group(1))  # the step it applied at
    assert AT_S < t0 <= AT_S + 0.05  # the next step after it was given
    return s, t0, said[0], events


def test_a_depth_target_arrives_at_t_b_without_overshoot(tmp_path):
    s, t0, said, events = _fly(_hold(), tmp_path, depth=0.5, tb=5.0)
    assert said == "target depth 0.50 m: from the next step, reached by t_b = 5 s"
    assert f"convergence restarted at t = {t0:.2f} s with t_b = 5 s" in events
    t0 -= 1e-6  # (the log rounds to 10 ms)
    t, z = s["t_s"], s["depth_est_m"]
    assert np.all(s["depth_d_m"][t >= t0] == 0.5) and np.all(s["depth_d_m"][t < t0] < 0.2)
    after = t >= t0 + 5.0 - 0.02  # t_b, less one period
    assert np.abs(z[after] - 0.5).max() < 0.02  # inside the 2 cm band from t_b on
    assert (z[t >= t0] - 0.5).max() < 0.005  # overshoot under 0.5 cm (measured: 0.12 cm)
    mid = np.interp(t0 + 2.5, t, z)  # the time-base generator: not there early
    assert 0.25 < mid < 0.45


def test_a_heading_target_goes_the_short_way_and_arrives_at_t_b(tmp_path):
    s, t0, said, _ = _fly(_hold(), tmp_path, heading_deg=330.0, tb=5.0)
    t0 -= 1e-6  # +90 deg from the 240 deg start
    assert said.startswith("target heading 330°")
    t = s["t_s"]
    err = (s["yaw_deg"] - 330.0 + 180.0) % 360.0 - 180.0
    assert np.abs(err[t >= t0 + 5.0 - 0.02]).max() < 2.0
    assert err[t >= t0].max() < 1.0  # overshoot under 1 deg (measured: 0.25)
    half = float(np.interp(t0 + 2.5, t, np.degrees(np.unwrap(np.radians(s["yaw_deg"])))) % 360.0)
    assert 260.0 < half < 310.0  # half way up through 270 and 300 at t_b/2, not the long way down


def test_pid_follows_a_smooth_reference_that_arrives_at_the_ramp(tmp_path):
    prof = load_profile(ROOT / "profiles/paper-pid.yaml",
                        overrides={"mission.duration_s": 25.0, "sim.boot_elapsed_s": 30.0})
    cmd, line = target_command(prof, np.ones(6, bool), None, None, 0.6, None, None)
    assert cmd.ramp_s == DEFAULT_RAMP_S and cmd.tb_s is None and line.endswith("reached by a 5-s reference")


def test_targets_the_mission_cannot_meet_are_refused_with_the_reason():
    prof = _hold()
    mask = np.zeros(6, bool)
    mask[[2, 3, 5]] = True
    eta = np.zeros(6)
    eta[2], eta[5] = 0.3, math.radians(90.0)
    with pytest.raises(ValueError, match="give a depth"):
        target_command(prof, mask, 5.0, eta, None, None, None)
    with pytest.raises(ValueError, match="outside the envelope"):
        target_command(prof, mask, 5.0, eta, 1.5, None, None)
    no_yaw = mask.copy()
    no_yaw[5] = False
    with pytest.raises(ValueError, match="heading is not flown"):
        target_command(prof, no_yaw, 5.0, eta, None, 1.0, None)
    with pytest.raises(ValueError, match="t_b must be"):
        target_command(prof, mask, 5.0, eta, 0.5, None, -1.0)
    weak = load_profile(HOLD, overrides={"controller.tau_limit": {"z": 80, "roll": 8, "yaw": 0.5}})
    with pytest.raises(ValueError, match=r"needs t_b >= \d"):  # 180 deg in 1 s on a 0.5 N·m clamp
        target_command(weak, mask, 5.0, eta, None, math.radians(270.0), 1.0)
    cmd, _ = target_command(weak, mask, 5.0, eta, None, math.radians(270.0), 30.0)
    assert cmd.targets == ((5, math.radians(270.0)),) and cmd.tb_s == 30.0


def test_a_profile_flies_its_legs_each_reached_at_its_t_b(tmp_path):
    legs = [{"at_s": 5.0, "depth": 0.5, "t_b_s": 4.0}, {"at_s": 14.0, "heading_deg": 330.0}]
    prof = _hold(**{"mission.legs": legs})
    res = asyncio.run(dry_run_async(prof, tmp_path))
    assert res.reason == "mission complete"
    s, _ = read_csv(res.run_dir / "telemetry.csv")
    events = (res.run_dir / "events.log").read_text()
    assert "leg at 5 s: target depth 0.50 m: from the next step, reached by t_b = 4 s" in events
    # no t_b of its own: the one in force, the first leg's
    assert "leg at 14 s: target heading 330°: from the next step, reached by t_b = 4 s" in events
    t = s["t_s"]
    z_err = np.abs(s["depth_est_m"] - 0.5)[(t >= 5.0 + 4.0) & (t < 14.0)]
    y_err = np.abs((s["yaw_deg"] - 330.0 + 180.0) % 360.0 - 180.0)[t >= 14.0 + 4.0 + 0.05]
    assert z_err.max() < 0.02 and y_err.max() < 2.0
    assert np.abs(s["depth_est_m"] - 0.5)[t >= 14.0].max() < 0.02  # the heading leg kept the depth
    assert load_profile(res.run_dir / "profile.yaml").mission.legs == prof.mission.legs  # the run says what it flew


@pytest.mark.parametrize("legs, where, problem", [
    ([{"at_s": 5.0}], "mission.legs[0]", "a leg needs a depth and/or a heading_deg"),
    ([{"at_s": 5.0, "depth": 0.5}, {"at_s": 5.0, "depth": 0.6}], "mission.legs[1].at_s", "is not after"),
    ([{"at_s": 30.0, "depth": 0.5}], "mission.legs[0].at_s", "the mission (25 s) is over"),
    ([{"at_s": 5.0, "depth": 2.0}], "mission.legs[0].depth", "outside the safety envelope"),
    ([{"at_s": 5.0, "depth": 0.5, "speed": 1}], "mission.legs[0].speed", "unknown key"),
])
def test_legs_the_mission_could_not_fly_are_refused_when_the_profile_loads(tmp_path, legs, where, problem):
    from gcs.profile import ProfileError

    with pytest.raises(ProfileError, match=re.escape(where) + ".*" + re.escape(problem)):
        _hold(**{"mission.legs": legs})


def test_a_leg_not_flown_leaves_the_operators_pending_target_as_it_is(tmp_path):
    weak = {"z": 80, "roll": 8, "yaw": 0.5}  # a heading clamp no 180 deg turn in 1 s fits
    prof = _hold(**{"controller.tau_limit": weak, "loop.trigger": "fixed",  # steps every 20 ms from t = 0
                    "mission.legs": [{"at_s": 5.0, "heading_deg": 60.0, "t_b_s": 1.0}]})  # from 240 deg
    said = []

    def on_mission(m):
        def give(rec):
            if not said and rec.t_s >= 5.0 - 0.01:  # the step before the leg's: pending when the leg comes
                said.append(rec.t_s)
                m.set_target(0.3, None, 3.0)
        m.observers.append(give)

    res = asyncio.run(dry_run_async(prof, tmp_path, on_mission=on_mission))
    events = (res.run_dir / "events.log").read_text()
    assert "leg at 5 s not flown: heading error 180° needs t_b >=" in events, events
    assert 4.99 <= said[0] < 5.0  # (the leg is taken at the first step from 5 s on: the next)
    assert "with t_b = 3 s" in events  # the operator's target went on
    s, _ = read_csv(res.run_dir / "telemetry.csv")
    assert s["depth_d_m"][-1] == 0.3


@pytest.mark.parametrize("fed", [True, False])
def test_a_fast_depth_leg_arrives_at_t_b_without_overshoot_when_its_move_is_fed_forward(tmp_path, fed):
    """The issue's 0.5 -> 0.8 m with t_b 2 s: fed forward, inside 2 cm from t_b (less one period) and under
    0.5 cm past the target (measured 0.21-0.35 cm, inside from 1.59 s); the law alone lags its barometer,
    overshoots ~0.9 cm and leaves the band after t_b (measured 2.25-2.31 s)."""
    legs = [{"at_s": 2.0, "depth": 0.5, "t_b_s": 5.0}, {"at_s": 12.0, "depth": 0.8, "t_b_s": 2.0}]
    prof = _hold(**{"mission.duration_s": 18.0, "mission.legs": legs, "controller.target_feedforward": fed})
    res = asyncio.run(dry_run_async(prof, tmp_path))
    assert res.reason == "mission complete"
    s, _ = read_csv(res.run_dir / "telemetry.csv")
    events = (res.run_dir / "events.log").read_text()
    t, err = s["t_s"], s["depth_est_m"] - 0.8
    leg = (t >= 12.0)
    after = t >= 12.0 + 0.02 + 2.0 - 0.02  # the step after the leg, plus t_b, less one period
    assert ("with t_b = 2 s (its move fed forward)" in events) == fed
    if fed:
        assert np.abs(err[after]).max() < 0.02 and err[leg].max() < 0.005
    else:
        assert err[leg].max() > 0.005
