"""Profile edits from the UI: validated by parse_profile, refusals as one-line reasons."""

import math

import pytest

from gcs.profile import AXES, load_profile
from gcs.tui.edits import (
    EditRefused,
    parse_assignments,
    parse_value,
    with_assignments,
    with_controller,
    with_differentiator,
    with_tb,
)

from .conftest import PROFILES, TUNED


@pytest.fixture(scope="module")
def tuned():
    return load_profile(TUNED, overrides={"mission.duration_s": 20.0})


@pytest.mark.parametrize("text, reason", [
    ("-3", "controller.t_b_s: expected a positive number, got -3"),
    ("0", "controller.t_b_s: expected a positive number, got 0"),
    ("abc", "controller.t_b_s: expected a positive number, got 'abc'"),
    ("21", "controller.t_b_s: 21 s is longer than mission.duration_s (20 s)"),
    ("0.03", "shorter than two loop periods at loop.rate_hz = 50"),
    ("nan", "expected a finite number"),
    ("inf", "expected a finite number"),
    ("  ", "type t_b in seconds"),
])
def test_bad_tb_is_refused_with_a_one_line_reason(tuned, text, reason):
    with pytest.raises(EditRefused) as info:
        with_tb(tuned, text)
    assert reason in info.value.reason and "\n" not in info.value.reason


def test_good_tb_changes_only_tb(tuned):
    p = with_tb(tuned, " 20 ")  # equal to the duration is allowed
    assert p.controller.t_b_s == 20.0
    assert p.controller.smc == tuned.controller.smc and p.trajectory == tuned.trajectory
    assert with_tb(tuned, "0.04").controller.t_b_s == 0.04  # exactly two periods at 50 Hz


def test_tb_refused_for_a_controller_without_one():
    pid = load_profile(PROFILES / "paper-pid.yaml")
    with pytest.raises(EditRefused, match="only used by SMC-FT; the controller is PID"):
        with_tb(pid, "5")


def test_switching_controllers(tuned):
    asmc = with_controller(tuned, "asmc")
    assert asmc.controller.type == "asmc" and asmc.controller.t_b_s is None
    # ASMC's constant slope defaults to the SMC-FT slope after t_b (tbg.alpha_c)
    assert asmc.controller.smc.alpha == tuned.controller.tbg.alpha_c
    back = with_controller(asmc, "smcft")
    assert back.controller.type == "smcft" and back.controller.t_b_s == 5.0
    assert with_controller(asmc, "smcft", tb_s=3.0).controller.t_b_s == 3.0
    with pytest.raises(EditRefused, match=r"controller\.pid: required .* load a PID profile"):
        with_controller(tuned, "pid")
    with pytest.raises(EditRefused, match="unknown controller"):
        with_controller(tuned, "lqr")
    pid = with_controller(with_assignments(tuned, "pid.kp=100 pid.ki=1 pid.kd=80"), "pid")
    assert pid.controller.type == "pid" and pid.controller.t_b_s is None
    assert pid.controller.pid.kp == (0.0, 0.0, 100.0, 100.0, 0.0, 100.0)  # undriven axes zeroed


def test_smcft_default_tb_is_capped_by_a_short_mission():
    pid = load_profile(PROFILES / "paper-pid.yaml", overrides={"mission.duration_s": 3.0})
    # no smc section: refused, with the parser's reason
    with pytest.raises(EditRefused, match=r"controller\.smc: required"):
        with_controller(pid, "smcft")
    p = with_controller(with_assignments(pid, "smc.kd=10 smc.ki=0"), "smcft")
    assert p.controller.t_b_s == 3.0


def test_differentiator_toggle_resets_the_lowpass_for_levant(tuned):
    e = with_assignments(with_differentiator(tuned, "euler"), "differentiator.lowpass_tau_s=0.05")
    assert e.differentiator.type == "euler" and e.differentiator.lowpass_tau_s == 0.05
    lev = with_differentiator(e, "levant")
    assert lev.differentiator.type == "levant" and lev.differentiator.lowpass_tau_s == 0.0
    with pytest.raises(EditRefused, match="differentiator.type"):
        with_differentiator(tuned, "magic")


def test_assignments_per_axis_edit_keeps_the_other_axes(tuned):
    p = with_assignments(tuned, "smc.kappa.z=3, smc.kd.z=160;tbg.alpha_c.yaw=1.5")
    z, yaw = AXES.index("z"), AXES.index("yaw")
    for name, i, value in (("kappa", z, 3.0), ("kd", z, 160.0)):
        new, old = getattr(p.controller.smc, name), getattr(tuned.controller.smc, name)
        assert new[i] == value
        assert [v for k, v in enumerate(new) if k != i] == [v for k, v in enumerate(old) if k != i]
    assert p.controller.tbg.alpha_c[yaw] == 1.5 and p.controller.tbg.alpha_c[2] == 2.0


@pytest.mark.parametrize("text, reason", [
    ("smc.kd.z=0", "controller.smc.kd"),
    ("kd.z=1", "controller.kd: unknown key"),
    ("smc.kd.z", "expected key=value"),
    ("=3", "expected key=value"),
    ("smc..kd=3", "empty part"),
    ("", "type key=value"),
    ("mission.duration_s=2", "controller.t_b_s: 5 s is longer than mission.duration_s (2 s)"),
    ("t_b_s.z=3", "controller.t_b_s: expected a positive number"),
    ("mission.arm.z=1", "mission.arm is True, not a mapping"),
])
def test_bad_assignments_are_refused(tuned, text, reason):
    with pytest.raises(EditRefused) as info:
        with_assignments(tuned, text)
    assert reason in info.value.reason


def test_parse_values_and_paths():
    assert parse_value("-3") == -3 and isinstance(parse_value("-3"), int)
    assert parse_value("1e-3") == 1e-3 and parse_value("sat") == "sat" and parse_value("true") is True
    assert math.isnan(parse_value("nan"))
    assert parse_assignments("kd.z=1 mission.duration_s=30") == {
        ("controller", "kd", "z"): 1, ("mission", "duration_s"): 30}
