"""x and y with the same controllers (the paper's future work), on a position source."""

import numpy as np
import pytest

from gcs.runtime.mission import MissionError
from gcs.runtime.runner import dry_run


def _errors(res):
    h = res.mission.history
    t = np.asarray(h["t"])
    eta = np.asarray(h["eta"])
    d = np.asarray(h["eta_d"])
    e_xy = np.hypot(eta[:, 0] - d[:, 0], eta[:, 1] - d[:, 1])
    e_yaw = np.degrees(np.abs((eta[:, 5] - d[:, 5] + np.pi) % (2 * np.pi) - np.pi))
    return t, e_xy, e_yaw


def test_circle_with_heading_along_the_path_converges_at_tb(paper_profile, tmp_path):
    prof = paper_profile("circle-smcft.yaml", mission={"duration_s": 25.0})
    res = dry_run(prof, out_dir=tmp_path)
    assert res.reason == "mission complete"
    t, e_xy, e_yaw = _errors(res)
    tb = prof.controller.t_b_s
    half = e_xy[np.searchsorted(t, tb / 2)]
    print(f"circle: xy error e0 {e_xy[0]:.2f} m, at t_b/2 {half:.2f} m, "
          f"max after t_b {e_xy[t >= tb].max() * 100:.2f} cm; "
          f"heading max after t_b {e_yaw[t >= tb].max():.2f} deg")
    assert 0.3 * e_xy[0] <= half <= 0.7 * e_xy[0]
    assert e_xy[t >= tb].max() < 0.05
    assert e_yaw[t >= tb].max() < 2.0


def test_lawnmower_tracks(tmp_path):
    from gcs.profile import load_profile

    from .conftest import PROFILES

    text = (PROFILES / "circle-smcft.yaml").read_text()
    line = next(ln for ln in text.splitlines() if ln.strip().startswith("plane:"))
    f = tmp_path / "lawnmower.yaml"
    f.write_text(text.replace(line, "  plane: {type: lawnmower, origin: [0, 0], length: 4, spacing: 1.5, legs: 2, "
                                    "speed_mps: 0.15, turn_s: 6}"))
    prof = load_profile(f, overrides={"mission.duration_s": 60.0})
    res = dry_run(prof, out_dir=tmp_path)
    t, e_xy, e_yaw = _errors(res)
    tb = prof.controller.t_b_s
    print(f"lawnmower: xy max after t_b {e_xy[t >= tb].max() * 100:.2f} cm, heading {e_yaw[t >= tb].max():.2f} deg")
    assert e_xy[t >= tb].max() < 0.05 and e_yaw[t >= tb].max() < 3.0


def test_no_positioning_is_refused_with_a_reason(paper_profile, tmp_path):
    prof = paper_profile("circle-smcft.yaml", sim={"positioning": False},
                         mission={"duration_s": 10.0, "depth_source": "scaled_pressure2"})
    with pytest.raises(MissionError, match="LOCAL_POSITION_NED.*DVL"):
        dry_run(prof, out_dir=tmp_path)
    # and nothing was left commanded: the simulator is disarmed
