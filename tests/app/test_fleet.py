"""Several vehicles, one process, one common t0, one t_b: they arrive together."""

import asyncio
import json
from pathlib import Path

import numpy as np
import pytest

from gcs.profile import ProfileError, fleet_members, load_profile, parse_profile, profile_to_dict
from gcs.runtime.fleet import run_fleet

ROOT = Path(__file__).resolve().parents[2]
FLEET = ROOT / "profiles" / "fleet-3-smcft.yaml"


def test_fleet_section_expands_into_member_profiles():
    p = load_profile(FLEET)
    members = fleet_members(p)
    assert len(members) == 3
    assert [m.sim.initial_depth_m for m in members] == [0.1, 0.9, 0.85]
    assert all(m.controller == p.controller for m in members)
    assert parse_profile(profile_to_dict(p), "again") == p  # round trip keeps the fleet


def test_bad_fleet_member_names_its_index_and_key(tmp_path):
    text = FLEET.read_text().replace("initial_depth_m: 0.9,", "initial_depth_m: -5,")
    f = tmp_path / "f.yaml"
    f.write_text(text)
    with pytest.raises(ProfileError, match=r"fleet\[1\]\.sim\.initial_depth_m|fleet\.1\.sim\.initial_depth_m"):
        load_profile(f)


def test_three_vehicles_converge_together_at_tb(tmp_path):
    members = fleet_members(load_profile(FLEET))
    res = asyncio.run(run_fleet(members, tmp_path))
    tb = res.summary["t_b_s"]
    t0 = res.t0
    for run in res.runs:
        m = run.mission
        assert m.t_start == pytest.approx(t0)  # one common start
        t = np.asarray(m.history["t"])
        eta = np.asarray(m.history["eta"])
        eta_d = np.asarray(m.history["eta_d"])
        e_depth = np.abs(eta[:, 2] - eta_d[:, 2])
        e_yaw = np.degrees(np.abs((eta[:, 5] - eta_d[:, 5] + np.pi) % (2 * np.pi) - np.pi))
        assert e_depth[t >= tb].max() <= 0.02 and e_yaw[t >= tb].max() <= 2.0, "left the band after t_b"
    for v in res.summary["vehicles"]:
        for axis in ("depth", "yaw"):
            ct = v[f"{axis}_convergence_s"]
            assert ct is not None and 0.7 * tb <= ct <= tb, f"{v['name']} {axis} converged at {ct} (t_b {tb})"
    sm = res.summary
    print("convergence after t0:", [(v["depth_convergence_s"], v["yaw_convergence_s"]) for v in sm["vehicles"]],
          "spread depth", sm["depth_convergence_spread_s"], "s, heading", sm["yaw_convergence_spread_s"], "s")
    s = json.loads((res.out_dir / "fleet_summary.json").read_text())
    assert len(s["vehicles"]) == 3 and (res.out_dir / "fleet.md").is_file()
    # each vehicle had its own sysid and run directory
    assert len({r.run_dir for r in res.runs}) == 3
    assert sorted(r.mission.vehicle.link.vehicle_sysid for r in res.runs) == [1, 2, 3]
