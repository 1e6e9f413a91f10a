"""Figure 5: malformed profiles → ``gcs check`` / ``gcs dry-run`` exit 2 with ONE line naming
the problem, never a traceback. All cases in process (``gcs.cli.main``), a sample of them
through the real command in subprocesses (``python -m gcs``)."""

import subprocess
import sys

import pytest
import yaml

from gcs.cli import main

from .conftest import ROOT, TUNED

BASE = yaml.safe_load(TUNED.read_text())


def _set(path, value):
    """The tuned profile with ``path`` (dotted) set to ``value`` (``...`` deletes it)."""
    import copy

    d = copy.deepcopy(BASE)
    *head, last = path.split(".")
    node = d
    for k in head:
        node = node[k]
    if value is ...:
        del node[last]
    else:
        node[last] = value
    return yaml.safe_dump(d, sort_keys=False)


def _raw(text):
    return text


# (label, profile text or bytes, a word the one-line error must contain)
CASES = [
    # not YAML / not a mapping
    ("empty file", "", "empty"),
    ("only a comment", "# nothing here\n", "empty"),
    ("binary file", bytes(range(256)) * 4, "bad.yaml"),
    ("utf-16 bytes", "name: x\n".encode("utf-16"), "bad.yaml"),
    ("unclosed list", "controller: [1, 2\n", "line"),
    ("unclosed quote", 'name: "abc\n', "line"),
    ("tab indentation", "controller:\n\ttype: smcft\n", "line"),
    ("bad indentation", "controller:\n  type: smcft\n    t_b_s: 5\n", "line"),
    ("duplicate-ish mapping in list", "- a\n- b\n", "mapping"),
    ("top level scalar", "42\n", "mapping"),
    ("top level string", "hello\n", "mapping"),
    ("yaml alias bomb", "a: &a [1, 1, 1, 1, 1, 1, 1, 1, 1, 1]\n"
                        "b: &b [*a, *a, *a, *a, *a, *a, *a, *a, *a, *a]\n"
                        "c: &c [*b, *b, *b, *b, *b, *b, *b, *b, *b, *b]\n"
                        "d: &d [*c, *c, *c, *c, *c, *c, *c, *c, *c, *c]\n"
                        "e: [*d, *d, *d, *d, *d, *d, *d, *d, *d, *d]\n", "bad.yaml"),
    # unknown keys
    ("unknown top-level key", _set("bogus_key", 1), "bogus_key"),
    ("unknown controller key", _set("controller.t_b", 5.0), "t_b"),
    ("unknown safety key", _set("safety.max_depth", 5.0), "max_depth"),
    ("unknown smc key", _set("controller.smc.kp", 1.0), "kp"),
    ("unknown trajectory axis", _set("trajectory.heave", {"type": "constant", "value": 0.5}), "heave"),
    ("unknown sim key", _set("sim.gravity", 9.8), "gravity"),
    # wrong types
    ("rate as string", _set("loop.rate_hz", "fast"), "rate_hz"),
    ("rate as list", _set("loop.rate_hz", [50]), "rate_hz"),
    ("t_b as string", _set("controller.t_b_s", "five"), "t_b_s"),
    ("duration as bool", _set("mission.duration_s", True), "duration_s"),
    ("arm as string", _set("mission.arm", "maybe"), "arm"),
    ("controller as list", _set("controller", [1, 2]), "controller"),
    ("safety as scalar", _set("safety", 3), "safety"),
    ("kd as string", _set("controller.smc.kd", "big"), "kd"),
    ("axes as string", _set("controller.axes", "z"), "axes"),
    ("gcs_sysid as float", _set("connection.gcs_sysid", 2.5), "gcs_sysid"),
    ("name as mapping", _set("name", {"a": 1}), "name"),
    ("tlog as number", _set("logging.tlog", 3), "tlog"),
    ("depth noise as string", _set("sim.depth_noise_m", "low"), "depth_noise_m"),
    # bad choices
    ("unknown controller type", _set("controller.type", "lqr"), "type"),
    ("unknown output mode", _set("output.mode", "joystick"), "mode"),
    ("unknown depth source", _set("mission.depth_source", "sonar"), "depth_source"),
    ("unknown differentiator", _set("differentiator.type", "magic"), "type"),
    ("unknown switching", _set("controller.smc.switching", "tanh2"), "switching"),
    ("unknown trajectory type", _set("trajectory.z", {"type": "zigzag"}), "type"),
    ("unknown axis in axes", _set("controller.axes", ["z", "surge2"]), "surge2"),
    ("bad url", _set("connection.url", "carrier-pigeon"), "url"),
    # out of range
    ("negative t_b", _set("controller.t_b_s", -3), "t_b_s"),
    ("zero rate", _set("loop.rate_hz", 0), "rate_hz"),
    ("huge rate", _set("loop.rate_hz", 1e9), "rate_hz"),
    ("negative duration", _set("mission.duration_s", -1), "duration_s"),
    ("nan duration", _set("mission.duration_s", float("nan")), "duration_s"),
    ("inf t_b", _set("controller.t_b_s", float("inf")), "t_b_s"),
    ("gcs_sysid 0", _set("connection.gcs_sysid", 0), "gcs_sysid"),
    ("gcs_sysid 300", _set("connection.gcs_sysid", 300), "gcs_sysid"),
    ("thrust fraction 2", _set("output.max_thrust_fraction", 2.0), "max_thrust_fraction"),
    ("thrust fraction 0", _set("output.max_thrust_fraction", 0.0), "max_thrust_fraction"),
    ("negative kd", _set("controller.smc.kd", {"z": -150, "roll": 2.0, "yaw": 2.5}), "kd"),
    ("alpha0 zero", _set("controller.tbg.alpha0", 0), "alpha0"),
    ("delta above 1", _set("controller.tbg.delta", 2.0), "delta"),
    ("negative heartbeat timeout", _set("safety.heartbeat_timeout_s", -2.0), "heartbeat_timeout_s"),
    ("zero stale time", _set("safety.depth_stale_s", 0), "depth_stale_s"),
    ("negative battery", _set("sim.battery_v", -14.8), "battery_v"),
    ("negative sinusoid period", _set("trajectory.z", {"type": "sinusoid", "offset": 0.5, "amplitude": 0.25,
                                                       "period_s": -20}), "period_s"),
    # contradictory
    ("min depth above max", _set("safety.min_depth_m", 2.0), "depth"),
    ("reference below the envelope", _set("safety.max_depth_m", 0.3), "depth"),
    ("start below the floor", _set("sim.initial_depth_m", 5.0), "depth"),
    ("t_b longer than the mission", _set("mission.duration_s", 2.0), "t_b_s"),
    ("missing controller type", _set("controller.type", ...), "type"),
    # the simulator's own parameters, validated by sitl.params through the profile
    ("negative vehicle mass", _set("sim.vehicle", {"mass": -3}), "sim.vehicle.mass"),
    ("vehicle mass as string", _set("sim.vehicle", {"mass": "heavy"}), "sim.vehicle.mass"),
    ("unknown vehicle key", _set("sim.vehicle", {"mas": 11.5}), "sim.vehicle.mas"),
    ("bad vehicle vector item", _set("sim.vehicle", {"inertia_kg_m2": [0.16, -1, 0.16]}),
     "sim.vehicle.inertia_kg_m2[1]"),
    ("short vehicle vector", _set("sim.vehicle", {"r_g_m": [0, 0]}), "sim.vehicle.r_g_m"),
    ("battery above the T200 tables", _set("sim.battery_v", 16.5), "battery_v"),
]

# The sim section reaches the simulator only on a dry run: each of these used to pass
# ``gcs check`` and end ``gcs dry-run`` in a traceback.
SIM_CASES = {
    "negative vehicle mass": "sim.vehicle.mass: expected a positive number, got -3 (line ",
    "vehicle mass as string": "sim.vehicle.mass: expected a positive number, got 'heavy' (line ",
    "unknown vehicle key": "sim.vehicle.mas: unknown key (expected one of: ",
    "bad vehicle vector item": "sim.vehicle.inertia_kg_m2[1]: expected a positive number, got -1 (line ",
    "battery above the T200 tables": "sim.battery_v: expected a voltage in [12, 16] V",
}


def _expect_one_line(code, err, word, path):
    lines = err.strip().splitlines()
    assert code == 2, (code, err)
    assert len(lines) == 1, err
    assert "Traceback" not in err
    assert lines[0].startswith("gcs: error:"), lines[0]
    assert word.lower() in lines[0].lower(), f"{word!r} not named in: {lines[0]}"
    assert str(path.name) in lines[0] or "bad.yaml" in lines[0]


def _write(tmp_path, content):
    f = tmp_path / "bad.yaml"
    (f.write_bytes if isinstance(content, bytes) else f.write_text)(content)
    return f


def test_at_least_50_cases():
    assert len(CASES) >= 50
    assert len({c[0] for c in CASES}) == len(CASES)


@pytest.mark.parametrize("label, content, word", CASES, ids=[c[0] for c in CASES])
def test_in_process_check_and_dry_run_exit_2_with_one_line(tmp_path, capsys, label, content, word):
    f = _write(tmp_path, content)
    for cmd in (["check", str(f)], ["dry-run", str(f), "--quiet", "--out", str(tmp_path / "runs")]):
        code = main(cmd)
        out = capsys.readouterr()
        _expect_one_line(code, out.err, word, f)
        assert out.out == ""
        if cmd[0] == "check":
            line = out.err.strip()
    print(f"FIG 5 {label:<32} -> exit 2: {line}")
    assert not (tmp_path / "runs").exists()  # nothing was flown


SAMPLE = [c for c in CASES if c[0] in {
    "empty file", "binary file", "unclosed list", "unknown top-level key", "rate as string",
    "unknown controller type", "negative t_b", "nan duration", "min depth above max", "t_b longer than the mission",
}]


@pytest.mark.parametrize("label, content, word", SAMPLE, ids=[c[0] for c in SAMPLE])
def test_real_cli_subprocess_exit_2_with_one_line(tmp_path, label, content, word):
    f = _write(tmp_path, content)
    cmd = ("check", "dry-run")[SAMPLE.index((label, content, word)) % 2]  # half of each
    r = subprocess.run([sys.executable, "-m", "gcs", cmd, str(f)], capture_output=True, text=True,
                       timeout=60, cwd=ROOT)
    print(f"FIG 5 subprocess gcs {cmd} [{label}] -> exit {r.returncode}: {r.stderr.strip()}")
    _expect_one_line(r.returncode, r.stderr, word, f)


@pytest.mark.parametrize("label", list(SIM_CASES))
@pytest.mark.parametrize("cmd", ["check", "dry-run"])
def test_sim_parameters_are_refused_by_check_and_dry_run_alike(tmp_path, label, cmd):
    content = next(c for c in CASES if c[0] == label)[1]
    f = _write(tmp_path, content)
    r = subprocess.run([sys.executable, "-m", "gcs", cmd, str(f), *(["--quiet", "--out", str(tmp_path / "runs")]
                                                                     if cmd == "dry-run" else [])],
                       capture_output=True, text=True, timeout=60, cwd=ROOT)
    _expect_one_line(r.returncode, r.stderr, SIM_CASES[label], f)
    assert f"{f}: {SIM_CASES[label]}" in r.stderr
    assert not (tmp_path / "runs").exists()
