"""Malformed profiles: each one raises ProfileError with a one-line message that names
the file and the key path (or, for malformed YAML, the line).

Every case is a YAML file written into tmp_path from the table below: either raw text /
bytes, or the valid BASE profile with one change (set a key, delete a key) dumped to YAML.
"""

from __future__ import annotations

import copy
import dataclasses
import inspect
import math
import re

import pytest
import yaml

from gcs import profile as profile_mod
from gcs.profile import ProfileError, load_profile, parse_profile

BASE: dict = {
    "name": "base",
    "connection": {"url": "sitl", "gcs_sysid": 255},
    "output": {"mode": "manual_control"},
    "loop": {"rate_hz": 10},
    "controller": {
        "type": "smcft",
        "t_b_s": 5.0,
        "smc": {
            "kappa": 5.0,
            "ki": {"z": 0.05, "roll": 0.005, "yaw": 0.001},
            "kd": {"z": 100, "roll": 0.1, "yaw": 0.1},
        },
        "tbg": {"alpha0": 1.005, "delta": 0.001},
    },
    "differentiator": {"type": "levant"},
    "trajectory": {
        "z": {"type": "sinusoid", "offset": 0.5, "amplitude": 0.25, "period_s": 20},
        "yaw": {"type": "sinusoid", "offset_deg": 270, "amplitude_deg": 30, "period_s": 20},
        "roll": {"type": "constant", "value_deg": 0},
    },
    "mission": {"duration_s": 60},
    "safety": {"min_depth_m": -0.2, "max_depth_m": 0.95},
    "logging": {"dir": "runs"},
    "sim": {"floor_depth_m": 1.0, "initial_depth_m": 0.2},
}

DELETE = object()
PID = {"kp": {"z": 100, "roll": 100, "yaw": 100}, "ki": 0, "kd": {"z": 80, "roll": 10, "yaw": 80}}


def patched(*changes) -> dict:
    """BASE with (dotted.path, value) changes applied; value DELETE removes the key."""
    data = copy.deepcopy(BASE)
    for path, value in changes:
        *parents, last = path.split(".")
        node = data
        for part in parents:
            node = node.setdefault(part, {})
        if value is DELETE:
            node.pop(last, None)
        else:
            node[last] = copy.deepcopy(value)
    return data


def dumped(*changes) -> str:
    return yaml.safe_dump(patched(*changes), sort_keys=False)


def case(key_path: str, *changes, match: str | None = None):
    """A table row: BASE with ``changes``; the error names ``key_path`` (and ``match``)."""
    cid = key_path + ("~" + match if match else "")
    return pytest.param(dumped(*changes), key_path, match, id=cid)


def raw(text: str | bytes, where: str, match: str | None = None, cid: str | None = None):
    """A table row from raw text or bytes; ``where`` is a key path or 'line N'."""
    return pytest.param(text, where, match, id=cid or where)


BASE_TEXT = dumped()

CASES = [
    # --- malformed YAML and files that are not profiles --------------------------------
    raw("", "line 1", "empty", cid="empty-file"),
    raw("# only a comment\n\n", "line 1", "empty", cid="comment-only"),
    raw("   \n\n  \n", "line 1", "empty", cid="whitespace-only"),
    raw("name: a\n\tb: 1\n", "line 2", "invalid YAML", cid="tab-in-mapping"),
    raw("- a\n- b\n", "line 1", "top level must be a mapping", cid="top-list"),
    raw("just a string\n", "line 1", "top level must be a mapping", cid="top-scalar"),
    raw("\n\n42\n", "line 3", "top level must be a mapping", cid="top-number"),
    raw("controller: [\n", "line 2", "invalid YAML", cid="unclosed-flow"),
    raw("name: a: b\n", "line 1", "invalid YAML", cid="nested-colon"),
    raw("controller:\n  type: pid\n   pid: 1\n", "line 3", "invalid YAML", cid="bad-indent"),
    raw("controller:\n\ttype: pid\n", "line 2", "invalid YAML", cid="tab-indent"),
    raw('name: "abc\n', "line 2", "invalid YAML", cid="unclosed-quote"),
    raw("name: a\n---\nname: b\n", "line 2", "invalid YAML", cid="two-documents"),
    raw("name: a\nname: b\n", "name", r"duplicate key \(first at line 1\) \(line 2\)", cid="dup-top"),
    raw(BASE_TEXT + "controller:\n  type: pid\n", "controller", "duplicate", cid="dup-section"),
    raw("controller:\n  type: pid\n  axes: [z]\n  type: asmc\n", "controller.type", "duplicate",
        cid="dup-nested"),
    raw(b"\x00\x01\x02\x03binary\xff", "line 1", "binary", cid="binary-nul"),
    raw(b"name: ok\n\x89PNG\r\n\x1a\n", "line 2", "binary", cid="binary-png-like"),
    raw("name: caf\u00e9\n".encode("latin-1"), "line 1", "UTF-8", cid="latin-1"),
    raw("name: !!python/object/apply:os.system [ls]\n", "name", "invalid YAML", cid="python-tag"),
    raw("name: !custom x\n", "name", "invalid YAML", cid="unknown-tag"),
    raw("sim:\n  vehicle: &v {self: *v}\n", "sim.vehicle.self", "recursive", cid="recursive-alias"),
    raw("name: *nope\n", "line 1", "invalid YAML", cid="undefined-alias"),
    raw("a: &a [" + ", ".join(["x"] * 10) + "]\n"
        + "".join(f"{n}: &{n} [" + ", ".join([f"*{p}"] * 10) + "]\n" for p, n in zip("abcdef", "bcdefg", strict=True)),
        "line 1", "too many YAML nodes", cid="alias-bomb"),
    raw("? [a, b]\n: 1\n", "line 1", "keys must be plain strings", cid="list-key"),
    raw(BASE_TEXT + "fleet:\n- {sim: {seed: 1}}\n- sim:\n    seed: -1\n", "fleet[1].sim.seed",
        rf"got -1 \(line {BASE_TEXT.count(chr(10)) + 4}\)", cid="fleet-item-line"),  # a list item's own line
    raw("1: one\n", "1", "keys must be strings", cid="int-key"),
    # --- unknown keys at every level ---------------------------------------------------
    case("bogus", ("bogus", 1), match="unknown key"),
    case("controler", ("controler", {}), match="did you mean 'controller'"),
    case("connection.uri", ("connection.uri", "sitl"), match="did you mean 'url'"),
    case("output.bogus", ("output.bogus", 1), match="unknown key"),
    case("loop.period_s", ("loop.period_s", 0.1), match="unknown key"),
    case("controller.gains", ("controller.gains", {}), match="unknown key"),
    case("controller.smc.kapa", ("controller.smc.kapa", 5), match="did you mean 'kappa'"),
    case("controller.tbg.eps", ("controller.tbg.eps", 0.005), match="unknown key"),
    case("controller.pid.kk", ("controller.type", "pid"), ("controller.t_b_s", DELETE),
         ("controller.pid", {**PID, "kk": 1}), match="unknown key"),
    case("differentiator.L", ("differentiator.L", 1), match="unknown key"),
    case("trajectory.heave", ("trajectory.heave", {"type": "constant", "value": 0}),
         match="unknown key"),
    case("trajectory.z.freq", ("trajectory.z.freq", 1), match="unknown key"),
    case("trajectory.z.amplitud", ("trajectory.z.amplitud", 1), match="did you mean 'amplitude'"),
    case("mission.repeat", ("mission.repeat", 2), match="unknown key"),
    case("safety.max_roll_deg", ("safety.max_roll_deg", 30), match="unknown key"),
    case("logging.level", ("logging.level", "debug"), match="unknown key"),
    case("sim.initial_yaw_rad", ("sim.initial_yaw_rad", 1.0), match="initial_yaw_deg"),
    case("controller.smc.kd.surge", ("controller.smc.kd", {"z": 1, "roll": 1, "yaw": 1, "surge": 1}),
         match="unknown axis"),
    # --- wrong types --------------------------------------------------------------------
    case("name", ("name", 5), match="expected a string, got 5"),
    case("name", ("name", "a/b"), match="slashes"),
    case("description", ("description", [1]), match="expected a string"),
    case("connection", ("connection", ["sitl"]), match="expected a mapping, got a list"),
    case("connection.url", ("connection.url", 14550), match="expected 'sitl'"),
    case("connection.gcs_sysid", ("connection.gcs_sysid", 1.5), match="integer"),
    case("connection.vehicle_sysid", ("connection.vehicle_sysid", True), match="got true"),
    case("loop.rate_hz", ("loop.rate_hz", "fast"), match="got 'fast'"),
    case("controller.smc.ki", ("controller.smc.ki", [0, 0, 0.05, 0.005, 0, 0.001]),
         match="mapping of axis name"),
    case("controller.smc.ki.z", ("controller.smc.ki", {"z": "0.05"}), match="got '0.05'"),
    case("controller.axes", ("controller.axes", "z"), match="list of axis names"),
    case("controller.pid.kp", ("controller.type", "pid"), ("controller.t_b_s", DELETE),
         ("controller.pid", {**PID, "kp": "high"})),
    case("mission.arm", ("mission.arm", "yes"), match="true or false"),
    case("logging.tlog", ("logging.tlog", 1), match="true or false"),
    case("sim.current_ned_mps", ("sim.current_ned_mps", [0, 0]), match="3 numbers"),
    case("sim.current_ned_mps[1]", ("sim.current_ned_mps", [0, "x", 0])),
    case("sim.vehicle", ("sim.vehicle", [1, 2]), match="mapping"),
    case("trajectory.roll", ("trajectory.roll", "zero"), match="expected a mapping"),
    case("trajectory.z.phase_deg", ("trajectory.z.phase_deg", "90")),
    # --- out of range -------------------------------------------------------------------
    case("connection.url", ("connection.url", "udp:0.0.0.0:14550"), match="udpin: or udpout:"),
    case("connection.url", ("connection.url", "udpin:0.0.0.0:99999"), match="1..65535"),
    case("connection.url", ("connection.url", "ftp://host"), match="expected 'sitl'"),
    case("connection.gcs_sysid", ("connection.gcs_sysid", 0), match="1..255"),
    case("connection.gcs_sysid", ("connection.gcs_sysid", 256), match="1..255"),
    case("connection.gcs_compid", ("connection.gcs_compid", -1), match="0..255"),
    case("connection.heartbeat_timeout_s", ("connection.heartbeat_timeout_s", 0)),
    case("output.mode", ("output.mode", "manual"), match="did you mean 'manual_control'"),
    case("output.max_thrust_fraction", ("output.max_thrust_fraction", 0), match=r"\(0, 1\]"),
    case("output.max_thrust_fraction", ("output.max_thrust_fraction", 1.5)),
    case("loop.rate_hz", ("loop.rate_hz", 200), match="cannot carry more than 100 Hz"),
    case("loop.rate_hz", ("loop.rate_hz", 0), match="positive"),
    case("controller.type", ("controller.type", "lqr"), match="pid, asmc, smcft"),
    case("controller.smc.kappa", ("controller.smc.kappa", -1),
         match="expected a positive number, got -1"),
    case("controller.smc.kappa.z", ("controller.smc.kappa", {"z": 0, "roll": 5, "yaw": 5})),
    case("controller.smc.ki.z", ("controller.smc.ki", {"z": -0.1}), match=">= 0"),
    case("controller.smc.switching", ("controller.smc.switching", "tanh"), match="sign, sat"),
    case("controller.smc.boundary.yaw", ("controller.smc.switching", "sat"),
         ("controller.smc.boundary", {"z": 0.1, "roll": 0.1, "yaw": 0})),
    case("controller.tbg.alpha0", ("controller.tbg.alpha0", 0), match="1 \\+ eps"),
    case("controller.tbg.delta", ("controller.tbg.delta", 1.0), match=r"\(0, 1\)"),
    case("controller.tau_limit.z", ("controller.tau_limit", {"z": -5, "roll": 10, "yaw": 10})),
    case("controller.tau_limit", ("controller.tau_limit", math.nan), match=".nan"),
    case("controller.t_b_s", ("controller.t_b_s", -1), match="positive"),
    case("controller.axes[1]", ("controller.axes", ["z", "z"]), match="twice"),
    case("controller.axes[0]", ("controller.axes", ["pitch"]), match="no pitch authority"),
    case("controller.axes[2]", ("controller.axes", ["z", "yaw", "heave"])),
    case("controller.axes", ("controller.axes", []), match="at least one"),
    case("differentiator.type", ("differentiator.type", "kalman")),
    case("differentiator.lambda1", ("differentiator.lambda1", 0)),
    case("differentiator.lambda2", ("differentiator.lambda2", 0.9), match="> 1"),
    case("differentiator.init", ("differentiator.init", "random"), match="first_sample, zero"),
    case("differentiator.lowpass_tau_s", ("differentiator.type", "euler"),
         ("differentiator.lowpass_tau_s", -1)),
    case("trajectory.z.type", ("trajectory.z.type", "spline")),
    case("trajectory.z.period_s", ("trajectory.z.period_s", 0)),
    case("trajectory.z.amplitude", ("trajectory.z.amplitude", -0.1)),
    case("mission.duration_s", ("mission.duration_s", 0)),
    case("mission.duration_s", ("mission.duration_s", -math.inf)),
    case("mission.depth_source", ("mission.depth_source", "bar30")),
    case("safety.depth_stale_s", ("safety.depth_stale_s", 0)),
    case("safety.max_depth_m", ("safety.max_depth_m", math.inf)),
    case("logging.dir", ("logging.dir", ""), match="non-empty"),
    case("sim.battery_v", ("sim.battery_v", 11), match=r"\[12, 16\] V"),  # the T200 tables' range
    case("sim.battery_v", ("sim.battery_v", 17)),
    case("sim.floor_depth_m", ("sim.floor_depth_m", 0), match="positive number or null"),
    case("sim.seed", ("sim.seed", -1)),
    case("sim.depth_noise_m", ("sim.depth_noise_m", -0.001)),
    case("sim.current_sigma_mps", ("sim.current_sigma_mps", -1)),
    # --- required keys and contradictions --------------------------------------------------
    case("controller", ("controller", DELETE), match="required"),
    case("controller.type", ("controller.type", DELETE), match="required"),
    case("controller.t_b_s", ("controller.t_b_s", DELETE), match="required when controller.type is smcft"),
    case("controller.t_b_s", ("controller.t_b_s", 120), match="longer than mission.duration_s"),
    case("controller.t_b_s", ("controller.t_b_s", 0.1), match="two loop periods"),
    case("controller.t_b_s", ("controller.type", "asmc"), ("controller.smc.alpha", 10),
         match="only used by controller.type smcft"),
    case("controller.pid", ("controller.type", "pid"), ("controller.t_b_s", DELETE),
         match="required when controller.type is pid"),
    case("controller.pid", ("controller.type", "pid"), ("controller.t_b_s", DELETE),
         ("controller.pid", {**PID, "kp": {"z": 1, "roll": 1}, "kd": {"z": 1, "roll": 1}}),
         match="all 0 on controlled axis yaw"),
    case("controller.smc.alpha", ("controller.type", "asmc"), ("controller.t_b_s", DELETE),
         match="required when controller.type is asmc"),
    case("controller.smc.alpha.roll", ("controller.type", "asmc"), ("controller.t_b_s", DELETE),
         ("controller.smc.alpha", {"z": 10, "roll": 0, "yaw": 10})),
    case("controller.smc", ("controller.smc", DELETE), match="required when controller.type is smcft"),
    case("controller.smc.kd", ("controller.smc.kd", DELETE), match="required"),
    case("controller.smc.kd.yaw", ("controller.smc.kd", {"z": 100, "roll": 0.1}),
         match="missing: yaw is in controller.axes"),
    case("controller.smc.kd.z", ("controller.smc.kd", {"z": 0, "roll": 0.1, "yaw": 0.1}),
         match="controlled axis z"),
    case("controller.smc.kappa.yaw", ("controller.smc.kappa", {"z": 5, "roll": 5})),
    case("controller.smc.boundary", ("controller.smc.switching", "sat"),
         match="required when controller.smc.switching is sat"),
    case("controller.tbg.alpha_c.yaw", ("controller.tbg.alpha_c", {"z": 10, "roll": 10})),
    case("controller.tau_limit.x", ("controller.axes", ["x", "z", "roll", "yaw"]),
         match="default covers z, roll and yaw only"),
    case("differentiator.lipschitz.yaw", ("differentiator.lipschitz", {"z": 1, "roll": 5})),
    case("differentiator.lowpass_tau_s", ("differentiator.lowpass_tau_s", 0.1),
         match="only used by differentiator.type euler"),
    case("connection.vehicle_sysid", ("connection.vehicle_sysid", 255), match="distinct system ids"),
    case("trajectory.z", ("trajectory.z", DELETE), match="needs a trajectory"),
    case("trajectory.z", ("trajectory", DELETE), match="needs a trajectory"),
    case("trajectory.x", ("trajectory.x", {"type": "constant", "value": 0}),
         match="not in controller.axes"),
    case("trajectory.z.type", ("trajectory.z", {"offset": 0.5}), match="required"),
    case("trajectory.z.amplitude", ("trajectory.z.amplitude", DELETE), match="required"),
    case("trajectory.yaw.offset", ("trajectory.yaw", {"type": "constant", "offset": 270}),
         match="unknown key"),
    case("trajectory.yaw.value", ("trajectory.yaw", {"type": "constant", "value": 4.7}),
         match="angle axis: write value_deg"),
    case("trajectory.z.value_deg", ("trajectory.z", {"type": "constant", "value_deg": 0.5}),
         match="length axis: write value"),
    case("trajectory.z", ("trajectory.z.amplitude", 0.6), match="reaches 1.1 m, outside the safety envelope"),
    case("trajectory.z", ("trajectory.z.offset", -0.1), match="outside the safety envelope"),
    case("trajectory.z.value", ("trajectory.z", {"type": "constant", "value": 2.0}), match="envelope"),
    case("trajectory.z.target", ("trajectory.z", {"type": "move", "target": 2.0, "duration_s": 5}),
         match="envelope"),
    case("trajectory.z.duration_s", ("trajectory.z", {"type": "move", "target": 0.5, "duration_s": 100}),
         match="longer than mission.duration_s"),
    case("trajectory.z.points[1][0]",
         ("trajectory.z", {"type": "waypoints", "points": [[0, 0.5], [0, 0.6]]}),
         match="strictly increasing"),
    case("trajectory.z.points", ("trajectory.z", {"type": "waypoints", "points": [[0, 0.5]]}),
         match="at least two"),
    case("trajectory.z.points[1][1]",
         ("trajectory.z", {"type": "waypoints", "points": [[0, 0.5], [5, 3.0]]}), match="envelope"),
    case("trajectory.z.points[1]", ("trajectory.z", {"type": "waypoints", "points": [[0, 0.5], [5]]})),
    case("trajectory.z.points[0][0]",
         ("trajectory.z", {"type": "waypoints", "points": [[-1, 0.5], [5, 0.5]]}), match=">= 0"),
    case("trajectory.yaw.points_deg",
         ("trajectory.yaw", {"type": "waypoints", "points_deg": {"0": 270}}), match="pairs"),
    case("safety.min_depth_m", ("safety.min_depth_m", 1.0), match="must be less than max_depth_m"),
    case("safety.max_depth_m", ("safety.min_depth_m", DELETE), ("safety.max_depth_m", -0.5),
         match="must be less than"),
    case("sim.initial_depth_m", ("sim.initial_depth_m", 0.99), ("safety.max_depth_m", 5.0),
         ("trajectory.z.amplitude", 0.1), ("sim.floor_depth_m", 0.9), match="below sim.floor_depth_m"),
    case("sim.initial_depth_m", ("sim.initial_depth_m", -1.0), match="outside the safety envelope"),
    case("estimator.health.window", ("estimator", {"health": {"window": 1}}), match="an integer in 2..1000"),
    case("estimator.health.spike_sigma", ("estimator", {"health": {"spike_sigma": 0}}), match="a positive number"),
    case("sim.sensors.depth_spike_count", ("sim", {"sensors": {"depth_spike_count": -1}}), match="an integer >= 0"),
    case("sim.sensors.depth_frozen_from_s", ("sim", {"sensors": {"depth_frozen_from_s": -2}}),
         match="a positive number or null"),
]


def test_the_table_is_big_enough():
    assert len(CASES) >= 50


@pytest.mark.parametrize("text, where, match", CASES)
def test_malformed_profile_is_one_line_naming_file_and_key(tmp_path, text, where, match):
    path = tmp_path / "bad.yaml"
    if isinstance(text, bytes):
        path.write_bytes(text)
    else:
        path.write_text(text, encoding="utf-8")
    with pytest.raises(ProfileError) as info:
        load_profile(path)
    err = info.value
    msg = str(err)
    assert isinstance(err, ValueError)
    assert "\n" not in msg and "\r" not in msg, msg
    assert msg.startswith(f"{path}: "), msg
    assert err.file == str(path)
    assert "Traceback" not in msg
    if where.startswith("line "):
        # malformed YAML: the line number is named, in the message and as an attribute
        assert msg.startswith(f"{path}: {where}: ") or f"({where})" in msg or where in msg, msg
        assert err.line == int(where.split()[1]), msg
    else:
        assert err.key_path == where, msg
        assert msg.startswith(f"{path}: {where}: "), msg
    if match:
        import re

        assert re.search(match, msg), msg


def test_base_profile_is_valid():
    """The table's cases are one change away from a valid profile."""
    p = parse_profile(copy.deepcopy(BASE))
    assert p.controller.type == "smcft"


# ----------------------------------------------------------------------------- meta-test

# Where each dataclass is read from in a profile (a profile built from BASE with these
# changes, and the YAML path of the mapping the dataclass comes from).
_WITH_PID = (("controller.type", "pid"), ("controller.t_b_s", DELETE), ("controller.pid", PID))
_WITH_MOVE = (("trajectory.z", {"type": "move", "target": 0.5, "duration_s": 10}),)
_WITH_WAYPOINTS = (("trajectory.z", {"type": "waypoints", "points": [[0, 0.3], [5, 0.5]]}),)
_WITH_XY = (("controller.axes", ["x", "y", "z", "roll", "yaw"]),
            ("controller.tau_limit", {"x": 40, "y": 40, "z": 80, "roll": 10, "yaw": 10}),
            ("controller.smc.kd", {"x": 60, "y": 60, "z": 100, "roll": 0.1, "yaw": 0.1}),
            ("controller.tbg.alpha_c", {"x": 1, "y": 1, "z": 10, "roll": 10, "yaw": 5}),
            ("differentiator.lipschitz", {"x": 1, "y": 1, "z": 1, "roll": 5, "yaw": 5}))
_WITH_CIRCLE = _WITH_XY + (("trajectory.plane", {"type": "circle", "center": [0, 0], "radius": 1.5, "period_s": 60}),
                           ("trajectory.yaw", {"type": "along_path"}))
_WITH_LAWNMOWER = _WITH_XY + (("trajectory.plane", {"type": "lawnmower", "origin": [0, 0], "length": 5,
                                                     "spacing": 2, "legs": 2, "speed_mps": 0.2}),)
LOCATIONS: dict[type, tuple[tuple, str]] = {
    profile_mod.Profile: ((), ""),
    profile_mod.ConnectionConfig: ((), "connection"),
    profile_mod.OutputConfig: ((), "output"),
    profile_mod.LoopConfig: ((), "loop"),
    profile_mod.ControllerConfig: ((), "controller"),
    profile_mod.PIDGains: (_WITH_PID, "controller.pid"),
    profile_mod.SMCGains: ((), "controller.smc"),
    profile_mod.TBGConfig: ((), "controller.tbg"),
    profile_mod.DifferentiatorConfig: ((), "differentiator"),
    profile_mod.EstimatorConfig: ((("estimator", {"depth": "kalman"}),), "estimator"),
    profile_mod.DepthHealthConfig: ((("estimator.health", {"window": 20}),), "estimator.health"),
    profile_mod.TrajectoryConfig: ((), "trajectory"),
    profile_mod.SinusoidRef: ((), "trajectory.z"),
    profile_mod.ConstantRef: ((), "trajectory.roll"),
    profile_mod.HoldRef: ((("trajectory.z", {"type": "hold"}),), "trajectory.z"),
    profile_mod.Leg: ((("mission.legs", [{"at_s": 5, "depth": 0.5}]),), "mission.legs.0"),
    profile_mod.MoveRef: (_WITH_MOVE, "trajectory.z"),
    profile_mod.WaypointsRef: (_WITH_WAYPOINTS, "trajectory.z"),
    profile_mod.AlongPathRef: (_WITH_CIRCLE, "trajectory.yaw"),
    profile_mod.CircleRef: (_WITH_CIRCLE, "trajectory.plane"),
    profile_mod.LawnmowerRef: (_WITH_LAWNMOWER, "trajectory.plane"),
    profile_mod.MissionConfig: ((), "mission"),
    profile_mod.SafetyConfig: ((), "safety"),
    profile_mod.LoggingConfig: ((), "logging"),
    profile_mod.SimConfig: ((), "sim"),
}
# Derived from a value, never read from a YAML mapping: nothing to reject.
NOT_FROM_YAML: set[type] = set()  # Endpoint is gcs.link.endpoint's (derived, never written as such)


def _module_dataclasses() -> set[type]:
    return {
        obj for _, obj in inspect.getmembers(profile_mod, inspect.isclass)
        if dataclasses.is_dataclass(obj) and obj.__module__.startswith(profile_mod.__name__ + ".")
    }


def test_every_dataclass_has_a_location_in_the_meta_test():
    # A new dataclass must be added to LOCATIONS (or NOT_FROM_YAML) to pass this.
    assert _module_dataclasses() == set(LOCATIONS) | NOT_FROM_YAML


@pytest.mark.parametrize("cls", list(LOCATIONS), ids=lambda c: c.__name__)
def test_every_dataclass_rejects_unknown_keys(cls):
    changes, where = LOCATIONS[cls]
    data = patched(*changes)
    parts = [int(x) if x.isdigit() else x for x in filter(None, where.split("."))]  # a number: a list item
    node = data
    for part in parts:
        node = node[part]
    # it is the right place: the section parses into this class...
    p = parse_profile(copy.deepcopy(data))
    obj = p
    for part in parts:
        obj = obj[part] if isinstance(part, int) else getattr(obj, part)
    assert type(obj) is cls
    # ... and every one of its keys is accepted while an unknown one is not
    node["no_such_key"] = 1
    with pytest.raises(ProfileError) as info:
        parse_profile(data, source="meta.yaml")
    shown = re.sub(r"\.(\d+)", r"[\1]", where)  # the error names a list item as legs[0]
    expected = f"{shown}.no_such_key" if where else "no_such_key"
    assert info.value.key_path == expected
    assert str(info.value).startswith(f"meta.yaml: {expected}: unknown key (expected one of: ")


def test_yaml_keys_follow_the_dataclass_fields():
    """Each dataclass's fields are exactly its YAML keys, with *_deg keys stored as *_rad
    (and the trajectory values under their plain name) — no hidden or missing keys."""
    for cls, (changes, where) in LOCATIONS.items():
        d = profile_mod.profile_to_dict(parse_profile(patched(*changes)))
        parts = [int(x) if x.isdigit() else x for x in filter(None, where.split("."))]
        node = d
        for part in parts:
            node = node[part]
        yaml_keys = set(node)  # (trajectory refs: "type" is the union's tag, a field too)
        names = {f.name for f in dataclasses.fields(cls)} - {"source"}
        mapped = set()
        for k in yaml_keys:
            if k.endswith("_deg") and k[:-4] + "_rad" in names:
                mapped.add(k[:-4] + "_rad")
            elif k.endswith("_deg") and k[:-4] in names:
                mapped.add(k[:-4])
            else:
                mapped.add(k)
        # optional members absent from this profile (e.g. smc.alpha for smcft) are None
        missing = names - mapped
        for name in missing:
            obj = parse_profile(patched(*changes))
            for part in parts:
                obj = obj[part] if isinstance(part, int) else getattr(obj, part)
            assert getattr(obj, name) is None, (cls.__name__, name)
        assert mapped <= names, (cls.__name__, mapped - names)


def _paths(node, prefix=()):
    if isinstance(node, dict):
        for k, v in node.items():
            yield (*prefix, k)
            yield from _paths(v, (*prefix, k))


def test_no_profile_content_gives_anything_but_a_one_line_profile_error():
    """Any value at any key (sim.vehicle's included) is either valid or one ProfileError line."""
    import random

    rng = random.Random(11)
    base = patched(("sim.vehicle", {"mass": 11.5, "r_g_m": [0, 0, 0.02]}))
    values = [None, True, -3, 0, 1e9, math.nan, math.inf, -math.inf, "x", "", [], [1, 2], [[0, "a"]], {}, {"z": -1},
              {"bogus": 1}, {"type": "constant"}, 12.5]
    paths = list(_paths(base))
    refused = 0
    for _ in range(600):
        data = copy.deepcopy(base)
        *head, last = rng.choice(paths)
        node = data
        for part in head:
            node = node[part]
        node[last] = copy.deepcopy(rng.choice(values))
        try:
            parse_profile(data, source="fuzz.yaml")
        except ProfileError as err:
            refused += 1
            assert "\n" not in str(err) and str(err).startswith("fuzz.yaml: "), str(err)
    assert refused > 300  # most of these are bad values
