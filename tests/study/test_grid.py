"""--vary: values read as --set reads them, relative xF values, the grid, one-line errors."""

from __future__ import annotations

from pathlib import Path

import pytest

from gcs.cli import main
from gcs.errors import ProfileError, UsageError
from gcs.profile import load_profile
from gcs.study.grid import Relative, combinations, parse_vary, plan_grid

PROFILES = Path(__file__).resolve().parents[2] / "profiles"
PID = str(PROFILES / "paper-pid.yaml")


def test_values_are_read_as_set_reads_them():
    v = parse_vary("controller.pid.kp={z: 50, yaw: 60},{z: 70}")
    assert v.values == ({"z": 50, "yaw": 60}, {"z": 70})  # commas inside braces do not split
    assert parse_vary("output.mode=manual_control,rc_override").values == ("manual_control", "rc_override")
    assert parse_vary("sim.battery_v=12,14.8").values == (12, 14.8)


def test_relative_values_scale_the_profiles_own_number():
    (point_a, point_b) = plan_grid([PID], [parse_vary("sim.vehicle.mass=x0.8,x1.2")], [0])
    base = load_profile(PID).sim.vehicle.mass
    assert base == 11.5
    assert point_a.profile.sim.vehicle.mass == 9.2  # exactly: rounded to 12 significant digits
    assert point_b.profile.sim.vehicle.mass == 13.8
    assert point_a.params == (("sim.vehicle.mass", 9.2),)
    assert isinstance(parse_vary("sim.vehicle.mass=x0.5").values[0], Relative)


def test_relative_value_on_a_mapping_says_to_name_an_axis():
    with pytest.raises(UsageError, match=r"scales a number.*name one axis"):
        plan_grid([PID], [parse_vary("controller.pid.kp=x2")], [0])
    (p,) = plan_grid([PID], [parse_vary("controller.pid.kp.z=x2")], [0])
    assert p.profile.controller.pid.kp[2] == 200.0


def test_grid_is_every_combination_first_key_slowest():
    combos = combinations([("a", [1, 2]), ("b", ["x", "y", "z"])])
    assert len(combos) == 6
    assert combos[0] == (("a", 1), ("b", "x")) and combos[3] == (("a", 2), ("b", "x"))
    assert combinations([]) == [()]
    pts = plan_grid([PID], [parse_vary("sim.battery_v=12,16"), parse_vary("output.mode=rc_override")], [0, 1])
    assert [(p.params[0][1], p.seed) for p in pts] == [(12, 0), (12, 1), (16, 0), (16, 1)]
    assert {p.profile.sim.seed for p in pts} == {0, 1}


def test_a_bad_value_is_the_profiles_one_line_error():
    with pytest.raises(ProfileError, match=r"sim\.battery_v"):
        plan_grid([PID], [parse_vary("sim.battery_v=12,-3")], [0])


@pytest.mark.parametrize("vary, needle", [
    ("sim.vehicle.masss=1,2", "masss"),
    ("sim.vehicle.mass=", "expected KEY=V1,V2"),
    ("sim.vehicle.mass=1,,2", "empty value"),
    ("sim.vehicle.mass=1,1", "given twice"),
    ("controller.pid.kp=x2", "name one axis"),
    ("output.mode=xfast", "output.mode"),
])
def test_sweep_rejects_bad_vary_with_one_line_before_anything_runs(tmp_path, capsys, vary, needle):
    out = tmp_path / "sw"
    assert main(["sweep", PID, "--vary", vary, "--out", str(out), "--quiet"]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("gcs: error:") and needle in err and "\n" not in err
    assert not out.exists()
