"""Hold as a mission (issue 22 item 1): the reference anchors at the measured depth and
heading and holds them until the operator stops it."""

from __future__ import annotations

import json
import math
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from gcs.control import Constant
from gcs.errors import UsageError
from gcs.profile import HoldRef, ProfileError, load_profile
from gcs.report.runs import read_csv
from gcs.runtime.build import build_trajectory
from gcs.runtime.runner import dry_run
from tests.standalone import standalone_sitl

ROOT = Path(__file__).resolve().parents[2]
HOLD = ROOT / "profiles/hold-smcft-50hz.yaml"


def test_the_hold_profile_has_no_end_and_holds_both_axes():
    p = load_profile(HOLD)
    assert math.isinf(p.mission.duration_s)
    assert isinstance(p.trajectory.z, HoldRef) and isinstance(p.trajectory.yaw, HoldRef)


def test_a_hold_is_the_value_measured_at_the_start():
    assert build_trajectory("z", HoldRef(), 0.37) == Constant(0.37)
    assert build_trajectory("yaw", HoldRef(), -2.0).sample(12.0) == (-2.0, 0.0, 0.0)


def test_a_hold_takes_no_value(tmp_path):
    f = tmp_path / "p.yaml"
    f.write_text(HOLD.read_text().replace("z:    {type: hold}", "z:    {type: hold, value: 0.5}"))
    with pytest.raises(ProfileError, match="trajectory.z"):
        load_profile(f)


def test_a_dry_run_of_an_open_ended_hold_is_refused_with_what_to_do():
    with pytest.raises(UsageError, match=r"--set mission.duration_s=60"):
        dry_run(load_profile(HOLD))


def test_the_hold_anchors_where_the_vehicle_is_and_holds_it(tmp_path):
    prof = load_profile(HOLD, overrides={"mission.duration_s": 30.0, "sim.boot_elapsed_s": 30.0})
    res = dry_run(prof, tmp_path)
    assert res.reason == "mission complete"
    s, _ = read_csv(res.run_dir / "telemetry.csv")
    t = s["t_s"]
    # the reference is what was measured at the first step, and it never moves
    assert s["depth_d_m"][0] == pytest.approx(s["depth_est_m"][0], abs=1e-4)
    assert np.ptp(s["depth_d_m"]) == 0.0 and np.ptp(s["yaw_d_deg"]) == 0.0
    assert abs((s["yaw_d_deg"][0] - s["yaw_deg"][0] + 180) % 360 - 180) < 0.05
    assert 0.1 < s["depth_d_m"][0] < 0.2  # the simulated vehicle started at 0.2 m and was rising
    late = t > 5.0
    e_z = (s["depth_est_m"] - s["depth_d_m"])[late]
    e_y = ((s["yaw_deg"] - s["yaw_d_deg"] + 180) % 360 - 180)[late]
    assert np.sqrt(np.mean(e_z**2)) < 0.002 and np.sqrt(np.mean(e_y**2)) < 0.3  # m, deg
    assert np.abs(s["depth_est_m"] - s["depth_d_m"]).max() < 0.03  # its rise at the start is braked


def _rows(out: Path) -> int:
    csvs = list(out.glob("*/telemetry.csv"))
    return max(0, len(csvs[0].read_text().splitlines()) - 1) if csvs else 0


@pytest.mark.slow
def test_gcs_run_holds_until_ctrl_c_and_then_stops_as_the_operator_asked(tmp_path):
    with standalone_sitl() as url:
        app = subprocess.Popen([sys.executable, "-m", "gcs", "run", str(HOLD), "--connect", url, "--out",
                                str(tmp_path), "--quiet", "--skip-preflight"], cwd=ROOT,
                               stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        try:
            deadline = time.monotonic() + 90.0  # the simulator boots first (~30 s)
            while time.monotonic() < deadline and _rows(tmp_path) < 300:  # 6 s held at 50 Hz
                time.sleep(0.2)
            app.send_signal(signal.SIGINT)
            out, err = app.communicate(timeout=30)
        finally:
            if app.poll() is None:
                app.kill()
    assert app.returncode == 0, out + err
    assert out.startswith("stopped by operator"), out
    (run,) = list(tmp_path.iterdir())
    m = json.loads((run / "metrics.json").read_text())
    assert m["duration_s"] > 5.0 and m["axes"]["depth"]["rmse_m"] < 0.005
    events = (run / "events.log").read_text()
    assert "disarm" in events.lower(), events
