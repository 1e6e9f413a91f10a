"""The thrust model's battery voltage in the mission: the stage, the logs, and a dry run on a 12 V pack."""

import csv
import json

import pytest

from gcs.control import Allocator, T200Curve
from gcs.runtime.runner import dry_run
from gcs.runtime.thrust_voltage import ThrustVoltage
from gcs.samples import Battery, Sample


def _report(volts, t_rx):
    return Sample(Battery(volts, 1.0, 90), 0.0, t_rx)


def test_the_stage_follows_reports_falls_back_when_stale_and_says_so_once_each():
    alloc = Allocator(curve=T200Curve.at_voltage(14.8))
    tv = ThrustVoltage(alloc, 14.8)
    notes = [tv.follow(0.0, None, count=False)]
    assert "no usable battery voltage from the vehicle yet" in notes[0] and tv.model_v == 14.8
    rep = _report(12.6, 0.5)
    notes += [tv.follow(t, rep) for t in (0.5, 0.52, 0.54)]  # the same report read on three steps
    assert "follows the vehicle's battery voltage (12.60 V" in notes[1] and notes[2:] == [None, None]
    assert tv.model_v == pytest.approx(12.6) and tv.source == "reported"
    assert tv.follow(5.5, rep) is None  # 5 s old: still counts
    note = tv.follow(6.6, rep)
    assert note is not None and "for 5 s" in note and "output.battery_v 14.8 V" in note
    assert tv.model_v == 14.8 and tv.source == "fallback"
    assert "follows" in tv.follow(7.0, _report(12.6, 7.0))
    assert tv.follow(7.5, _report(0.0, 7.5)) is None  # garbage: ignored, the last report still counts
    s = tv.summary()
    assert s["steps"] == {"fallback": 2, "reported": 5} and s["source"] == "reported"
    assert s["min"] == pytest.approx(12.6) and s["max"] == 14.8 and s["ignored_reports"] == 1


def test_a_report_below_the_tables_is_a_note_and_the_curve_stays_at_12_v():
    alloc = Allocator(curve=T200Curve.at_voltage(14.8))
    tv = ThrustVoltage(alloc, 14.8)
    note = tv.follow(1.0, _report(11.5, 1.0), count=False)
    assert "11.50 V, below the T200 tables" in note and alloc.curve.volts == 12.0
    # hovering at 12 V: reports just above and below the floor make no note each
    notes = [tv.follow(1.0 + k, _report(12.02 if k % 2 else 11.98, 1.0 + k)) for k in range(1, 8)]
    assert notes == [None] * 7 and tv.clamped
    tv.estimator = type(tv.estimator)(14.8, tau_s=0.001)  # (a fast filter: the next report is the value)
    note = tv.follow(20.0, _report(12.3, 20.0))
    assert note is not None and "follows" in note and not tv.clamped


def test_fixed_keeps_the_profile_voltage_whatever_is_reported():
    alloc = Allocator(curve=T200Curve.at_voltage(14.8))
    tv = ThrustVoltage(alloc, 14.8, follow=False)
    assert "thrust_voltage: fixed" in tv.follow(0.0, _report(12.0, 0.0))
    assert tv.follow(1.0, _report(12.0, 1.0)) is None and alloc.curve.volts == 14.8
    assert tv.summary()["source"] == "fixed"


def _figures(run_dir):
    m = json.loads((run_dir / "metrics.json").read_text())
    return m["axes"]["depth"]["rmse_m"], m["axes"]["yaw"]["rmse_deg"], m


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    """The 10 Hz tuned profile (it assumes 14.8 V) on a 14.8 V pack and on a 12 V pack, following
    the reported voltage, and on the 12 V pack with the model fixed at 14.8 V."""
    from gcs.profile import load_profile

    from .conftest import PROFILES

    out = {}
    for name, over in (("14.8", {}), ("12", {"sim": {"battery_v": 12.0}}),
                       ("12 fixed", {"sim": {"battery_v": 12.0}, "output": {"thrust_voltage": "fixed"}})):
        over = {**over, "mission": {"duration_s": 30.0}}
        prof = load_profile(PROFILES / "tuned-smcft-10hz.yaml", overrides=over)
        out[name] = dry_run(prof, out_dir=tmp_path_factory.mktemp("tv"), seed=0).run_dir
    return out


def test_a_14_8_v_profile_on_a_12_v_pack_uses_12_v_and_flies_within_1_5x(runs):
    z148, y148, m148 = _figures(runs["14.8"])
    z12, y12, m12 = _figures(runs["12"])
    bm = m12["battery_model_v"]
    assert bm["source"] == "reported" and bm["mode"] == "reported"
    assert 12.0 <= bm["min"] <= bm["max"] < 12.1  # the pack's ~12 V (clamped to the tables' floor)
    assert 14.5 < m148["battery_model_v"]["mean"] <= 14.8  # 14.8 V less the load sag
    assert z12 <= 1.5 * z148 and y12 <= 1.5 * y148
    rows = list(csv.DictReader((runs["12"] / "telemetry.csv").read_text().splitlines()))
    model = [float(r["model_v"]) for r in rows]
    reported = [float(r["battery_v"]) for r in rows if r["battery_v"]]
    assert min(model) >= 12.0 and max(model) < 12.1 and max(reported) < 12.05
    events = (runs["12"] / "events.log").read_text()
    assert events.count("thrust model:") == 1 and "below the T200 tables" in events


def test_the_model_fixed_at_14_8_v_on_a_12_v_pack_says_so(runs):
    *_, m = _figures(runs["12 fixed"])
    assert m["battery_model_v"]["source"] == "fixed" and m["battery_model_v"]["mean"] == 14.8
