"""What the app keeps of each vehicle between runs (gcs.measured) and ``gcs vehicle``."""

from __future__ import annotations

import json
import subprocess
import sys
from datetime import UTC, datetime
from pathlib import Path

import pytest

from gcs import measured
from gcs.control.authority import AxisFit
from gcs.control.feasibility import AxisModel
from gcs.link.codec import mavlink
from gcs.preflight.observe import hardware_uid

ROOT = Path(__file__).resolve().parents[2]
FIT = AxisFit(AxisModel("heading", inertia=0.06, linear_damping=0.0, quadratic_damping=5.2, hold=0.01, unit="N·m"),
              (0.03, 0.0, 0.09, 0.004), 0.04, 0.978, 280, 0.68)


def test_a_fit_is_kept_per_vehicle_and_read_back_as_it_was(tmp_path):
    when = datetime(2026, 12, 22, 4, 54, tzinfo=UTC)
    p = measured.remember("uid-00ab", FIT, tmp_path / "run-1", when)
    assert p.parent == measured.state_dir() / "vehicles" and p.name == "uid-00ab.json"
    axes, problem = measured.load("uid-00ab")
    assert problem is None and axes["heading"].fit == FIT
    assert axes["heading"].source() == f"run {tmp_path / 'run-1'}, 2026-12-22 04:54 UTC"
    assert measured.load("uid-ffff") == ({}, None)  # another vehicle: nothing
    assert measured.keys() == ["uid-00ab"]
    newer = AxisFit(FIT.model, FIT.stderr, 0.06, 0.99, 300, 0.7)
    measured.remember("uid-00ab", newer, tmp_path / "run-2")
    assert measured.load("uid-00ab")[0]["heading"].fit.delay_s == 0.06  # the latest turn wins
    assert measured.forget("uid-00ab") and not measured.forget("uid-00ab")


def test_an_unreadable_file_is_ignored_with_a_reason_and_overwritten_by_the_next_fit():
    p = measured.state_dir() / "vehicles" / "sysid-1.json"
    p.parent.mkdir(parents=True)
    for text in ("{not json", json.dumps({"format": 1, "axes": {"heading": {"fit": {"inertia": "x"}}}}),
                 json.dumps({"format": 99, "axes": {}})):
        p.write_text(text)
        axes, problem = measured.load("sysid-1")
        assert axes == {} and problem is not None and str(p) in problem and "gcs vehicle forget" in problem
    measured.remember("sysid-1", FIT, "run")
    assert measured.load("sysid-1")[0]["heading"].fit == FIT


def test_keys_name_the_hardware_or_the_sysid_and_nothing_else():
    assert measured.vehicle_key("00ab", 1) == "uid-00ab" and measured.vehicle_key(None, 3) == "sysid-3"
    with pytest.raises(ValueError, match="letters, digits"):
        measured.load("../etc")


def test_the_hardware_id_is_uid2_then_uid_then_none():
    def av(uid, uid2):
        return mavlink.MAVLink_autopilot_version_message(0, 0, 0, 0, 0, [0] * 8, [0] * 8, [0] * 8, 0, 0, uid, uid2)

    assert hardware_uid(av(0x1234, [0] * 17 + [7])) == "00" * 17 + "07"
    assert hardware_uid(av(0x1234, [0] * 18)) == "0000000000001234"
    assert hardware_uid(av(0, [0] * 18)) is None


def _gcs(*args):
    return subprocess.run([sys.executable, "-m", "gcs", *args], capture_output=True, text=True, timeout=60, cwd=ROOT)


def test_gcs_vehicle_lists_fits_and_forgets(tmp_path):
    assert "no vehicle measured yet" in _gcs("vehicle", "list").stdout
    measured.remember("uid-00ab", FIT, "runs/x")
    out = _gcs("vehicle", "list").stdout
    assert out.startswith("uid-00ab heading: M 0.06") and "dead time 40 ms" in out and "run runs/x" in out
    r = _gcs("vehicle", "forget", "uid-00ab")
    assert r.returncode == 0 and "dropped" in r.stdout
    r = _gcs("vehicle", "forget", "uid-00ab")
    assert r.returncode == 2 and "nothing measured for uid-00ab" in r.stderr
    r = _gcs("vehicle", "fit", str(tmp_path))
    assert r.returncode == 2 and "telemetry.csv" in r.stderr  # not a run: one line, no traceback


def test_a_measured_yaw_feeds_the_targets_and_the_pilots_moves_forward_on_that_vehicle_only():
    """gcs run and the TUI: the heading feed-forward of a new target (and of the pilot's jog) flies on the
    vehicle's stored fit instead of Wu's, and the run says so; another vehicle, or a stage feeding nothing,
    keeps what it had."""
    from types import SimpleNamespace

    from gcs.control import YAW, Z
    from gcs.control.feasibility import WU2018_HEAVE, WU2018_YAW
    from gcs.runtime.control_stage import ControllerStage
    from gcs.runtime.runner import measured_feedforward

    measured.remember("uid-00ab", FIT, "runs/x")

    def mission(models):
        notes: list[str] = []
        ctl = ControllerStage(None, 5.0, dict(models))  # type: ignore[arg-type]  (the law is not used here)
        return SimpleNamespace(stages=SimpleNamespace(pilot=None, controller=ctl), note=notes.append), notes

    m, notes = mission({Z: WU2018_HEAVE, YAW: WU2018_YAW})
    measured_feedforward(m, SimpleNamespace(hardware_uid="00ab", vehicle_sysid=1))
    assert m.stages.controller.models == {Z: WU2018_HEAVE, YAW: FIT.model}
    assert notes == [f"heading feed-forward on this vehicle's measured yaw "
                     f"({measured.load('uid-00ab')[0]['heading'].source()})"]
    other, said = mission({Z: WU2018_HEAVE, YAW: WU2018_YAW})
    measured_feedforward(other, SimpleNamespace(hardware_uid="ffff", vehicle_sysid=1))
    assert other.stages.controller.models[YAW] is WU2018_YAW and said == []
    bare, said = mission({})  # PID, ASMC or target_feedforward false: nothing to feed
    measured_feedforward(bare, SimpleNamespace(hardware_uid="00ab", vehicle_sysid=1))
    assert bare.stages.controller.models == {} and said == []
