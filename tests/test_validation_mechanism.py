"""One validation mechanism (issue 23 item 5) for the profile and the simulator's parameters: checks read their
siblings from the model, never from a context filled in field order; every per-axis value is resolved against
``controller.axes``; both sides word their own errors the same way, and the profile prints them unchanged."""

from __future__ import annotations

import ast
import dataclasses
from pathlib import Path

import pytest

from gcs.profile import ProfileError, load_profile, parse_profile
from gcs.profile.per_axis import Given
from sitl.params import VehicleParams

ROOT = Path(__file__).resolve().parents[1]
SHIPPED = sorted((ROOT / "profiles").glob("*.yaml"))


def _writes_into_the_context(source: str) -> list[int]:
    """Lines that store into a validation context: ``<...>.context[...] = ...``, ``ctx(...)[...] = ...`` and
    ``.context.update/setdefault(...)``."""
    lines = []
    for node in ast.walk(ast.parse(source)):
        targets = node.targets if isinstance(node, ast.Assign) else [node.target] if isinstance(
            node, (ast.AugAssign, ast.AnnAssign)) else []
        for t in targets:
            if isinstance(t, ast.Subscript) and "context" in ast.unparse(t.value) + (
                    ast.unparse(t.value.func) if isinstance(t.value, ast.Call) else ""):
                lines.append(node.lineno)
            if isinstance(t, ast.Subscript) and isinstance(t.value, ast.Call) and ast.unparse(t.value.func) == "ctx":
                lines.append(node.lineno)
        if isinstance(node, ast.Call) and isinstance(node.func, ast.Attribute) and node.func.attr in (
                "update", "setdefault") and "context" in ast.unparse(node.func.value):
            lines.append(node.lineno)
    return lines


def test_the_finder_sees_a_context_write():
    assert _writes_into_the_context("ctx(info)['axes'] = axes\ninfo.context['x'] = 1\ninfo.context.update(a=1)\n") \
        == [1, 2, 3]
    assert _writes_into_the_context("x = info.context.get('yaml')\n") == []


@pytest.mark.parametrize("package", ["gcs/profile", "sitl"])
def test_no_check_stores_a_fact_in_the_validation_context(package):
    offenders = [f"{p.relative_to(ROOT)}:{n}" for p in sorted((ROOT / package).rglob("*.py"))
                 for n in _writes_into_the_context(p.read_text(encoding="utf-8"))]
    assert offenders == []


def _values(obj, path=()):
    """(key path, value) of every field, nested sections included."""
    for f in dataclasses.fields(obj):
        v = getattr(obj, f.name)
        yield (*path, f.name), v
        if dataclasses.is_dataclass(v) and not isinstance(v, type):
            yield from _values(v, (*path, f.name))


@pytest.mark.parametrize("path", SHIPPED, ids=lambda p: p.name)
def test_every_per_axis_value_of_a_shipped_profile_is_resolved(path):
    """A YAML per-axis value is a Given until its section checks it against controller.axes: none is left."""
    profile = load_profile(path)
    left = [k for k, v in _values(profile) if isinstance(v, Given)]
    assert left == []
    # ...and the values are the resolved ones: a gain on an axis the controller does not drive is 0
    undriven = [i for i, a in enumerate(("x", "y", "z", "roll", "pitch", "yaw")) if a not in profile.controller.axes]
    gains = profile.controller.smc or profile.controller.pid
    assert gains is not None
    assert all(gains.kd[i] == 0.0 for i in undriven)


def _profile(**sections):
    data = {"controller": {"type": "pid", "pid": {"kp": {"z": 1, "roll": 1, "yaw": 1}, "ki": 0, "kd": 0}},
            "trajectory": {"z": {"type": "constant", "value": 0.5}, "roll": {"type": "constant", "value_deg": 0},
                           "yaw": {"type": "constant", "value_deg": 90}}}
    data.update(sections)
    return data


def test_a_check_across_sections_reads_the_sections_not_their_order():
    """t_b against mission.duration_s: the same error whether mission is written before or after the controller,
    and whether its duration is written or the default (60 s)."""
    ctl = {"type": "smcft", "t_b_s": 90, "smc": {"ki": 1, "kd": {"z": 1, "roll": 1, "yaw": 1}}}
    texts = []
    for data in ({"mission": {"duration_s": 60}, **_profile(controller=ctl)},
                 {**_profile(controller=ctl), "mission": {"duration_s": 60}}, _profile(controller=ctl)):
        with pytest.raises(ProfileError) as info:
            parse_profile(data)
        texts.append(str(info.value))
    assert texts[0] == texts[1] == texts[2]
    assert texts[0] == "<profile>: controller.t_b_s: 90 s is longer than mission.duration_s (60 s)"


def test_the_simulator_words_its_errors_as_the_profile_prints_them():
    """The same bad value, through the simulator's own entry and through the profile: the same words."""
    for value, shown in ((None, "null"), (True, "true"), (-3, "-3"), ("heavy", "'heavy'")):
        with pytest.raises(ValueError) as own:
            VehicleParams.from_dict({"mass": value}, "sim.vehicle")
        with pytest.raises(ProfileError) as via:
            parse_profile(_profile(sim={"vehicle": {"mass": value}}))
        assert str(own.value) == f"sim.vehicle.mass: expected a positive number, got {shown}"
        assert str(via.value) == f"<profile>: {own.value}"
