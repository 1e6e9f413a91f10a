"""Another station setting stream rates on our link (issue 13), end to end in the lock-step
dry run: ``gcs dry-run`` with a scripted second station (:mod:`tests.app.other_station`,
real MAVLink bytes, its own sysid/compid and heartbeat) on the simulator's channel.

- MAVProxy's defaults (every stream at 4 Hz when it connects, again every 15 s): the app
  undoes each change within 0.5 s and tracks; events.log names what it undid, once per change.
- A tug of war (4 Hz re-set ten times a second) and streams turned off (ten times a second):
  one clean stop, exit 1, one reason naming the rate and the station, no flapping.
"""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from gcs import cli
from gcs.runtime import streams

from .other_station import OtherStation, with_station

PROFILE = Path(__file__).resolve().parents[2] / "profiles" / "tuned-smcft-50hz.yaml"
STOP_FOR = "for 3 s, below 25 Hz: another station is setting stream rates (GCS sysid 255 compid 230)"


def dry_run(tmp_path: Path, duration_s: float, capsys) -> tuple[int, dict, list[str], str]:
    code = cli.main(["dry-run", str(PROFILE), "--out", str(tmp_path), "--quiet",
                     "--set", f"mission.duration_s={duration_s:g}"])
    (run_dir,) = [p for p in tmp_path.iterdir() if p.is_dir()]
    metrics = json.loads((run_dir / "metrics.json").read_text())
    events = (run_dir / "events.log").read_text().splitlines()
    return code, metrics, events, capsys.readouterr().out


def assert_no_flapping(safety_events: list[dict]) -> None:
    """Each state once: nothing went back to a state it had left."""
    states = [e["state"] for e in safety_events]
    assert len(states) == len(set(states)), states


def test_mavproxy_defaults_are_undone_and_the_mission_tracks(tmp_path, monkeypatch, capsys):
    station = OtherStation(rate_hz=4, every_s=15.0, start_s=8.0)
    with_station(monkeypatch, station)
    code, m, events, out = dry_run(tmp_path, 40.0, capsys)
    assert station.requests == 3  # at 8, 23 and 38 s
    assert code == 0 and out.startswith("mission complete"), out
    assert m["axes"]["depth"]["rmse_m"] <= 0.01 and m["axes"]["yaw"]["rmse_deg"] <= 0.5, m["axes"]
    assert m["axes"]["depth"]["rmse_from_s"] == pytest.approx(5.0, abs=0.05)  # after t_b
    assert m["safety_events"] == []
    undone = [e for e in events if "stream rates:" in e]
    assert len(undone) == station.requests, undone  # one line per change, not per re-send
    assert all("ATTITUDE at" in e and "(asked 50)" in e and "GCS sysid 255 compid 230" in e
               and "re-sending SET_MESSAGE_INTERVAL" in e for e in undone)
    rates = m["link"]["rates_hz"]
    for name in ("ATTITUDE", "SCALED_PRESSURE2"):
        assert rates[name]["requested_hz"] == 50.0
        assert rates[name]["seen_hz"] >= 48.0 and rates[name]["min_seen_hz"] >= 40.0, rates[name]
    assert m["link"]["stations"] == ["GCS sysid 255 compid 230"]


def test_without_the_guard_the_same_station_stops_the_mission(tmp_path, monkeypatch, capsys):
    """The guard is what keeps the mission flying: with it off, 4 Hz stays and the
    supervisor stops the mission once, cleanly."""
    monkeypatch.setattr(streams.RateDefence, "tick", lambda self, now_s: None)
    with_station(monkeypatch, OtherStation(rate_hz=4, every_s=15.0, start_s=3.0))
    code, m, events, out = dry_run(tmp_path, 12.0, capsys)
    assert code == 1 and out.startswith("stopped: ATTITUDE at 4 Hz " + STOP_FOR), out
    assert_no_flapping(m["safety_events"])
    assert not [e for e in events if "stream rates:" in e]


@pytest.mark.parametrize("rate_hz", [4, 0], ids=["tug-of-war-4hz", "streams-off"])
def test_a_station_that_keeps_resetting_stops_the_mission_once(tmp_path, monkeypatch, capsys, rate_hz):
    station = OtherStation(rate_hz=rate_hz, every_s=0.1, start_s=3.0)
    with_station(monkeypatch, station)
    code, m, events, out = dry_run(tmp_path, 12.0, capsys)
    reason = out.split(";")[0]
    assert code == 1 and reason.startswith("stopped: ATTITUDE at ") and reason.endswith(STOP_FOR), out
    ev = m["safety_events"]
    assert_no_flapping(ev)
    latched = [e for e in ev if "for 3 s" in e["state"]]
    assert len(latched) == 1 and latched[0] == ev[-1], ev  # one reason, the last word
    # rate_restore_s after the rate went low (a stale attitude is said first when nothing arrives)
    slow = [e for e in ev if "ATTITUDE below 25 Hz" in e["state"]]
    if slow:
        assert latched[0]["t_s"] - slow[0]["t_s"] == pytest.approx(3.0, abs=0.05)
    assert latched[0]["t_s"] - ev[0]["t_s"] >= 3.0 - 1e-6
    assert len(ev) <= 5, ev
    # one note for the whole fight, though the guard re-sent once a second per message
    assert len([e for e in events if "stream rates:" in e]) == 1
    assert m["link"]["rate_resends"] >= 3 * 4
    assert [e for e in events if "safety: " in e][-1].endswith(latched[0]["state"])
    # the mission ends Mission.LATCH_END_S after the latch, not at its 12 s duration
    assert m["duration_s"] == pytest.approx(latched[0]["t_s"] + 1.0, abs=0.05), (m["duration_s"], latched)
    # the loop's regime is said with hysteresis: at 4 Hz it flips at every sample, the note does not
    assert len([e for e in events if "loop: no attitude sample" in e]) <= 2, events
    assert len([e for e in events if "loop: on attitude samples again" in e]) <= 1, events


def test_a_second_pilot_with_our_sysid_stops_the_mission_naming_it(tmp_path, monkeypatch, capsys):
    """QGroundControl's joystick through the same router (sysid 255 compid 190, as ours: the
    vehicle obeys both): the mission stops once, neutral and disarmed, naming the station."""
    station = OtherStation(rate_hz=0, every_s=0.0, start_s=6.0, compid=190, pilot_hz=10.0)
    with_station(monkeypatch, station)
    code, m, events, out = dry_run(tmp_path, 20.0, capsys)
    assert station.requests > 0
    assert code == 1 and out.startswith("another pilot on the link: sysid 255 compid 190 sends MANUAL_CONTROL"), out
    assert 6.0 <= m["duration_s"] <= 6.5  # stopped at its first input
    assert [e for e in events if "disarmed" in e], events
    assert m["link"]["other_gcs"] == [255]


def test_a_pilot_with_another_sysid_is_only_noted(tmp_path, monkeypatch, capsys):
    """The vehicle ignores pilot input from any sysid but its GCS's: noted, the mission flies on."""
    with_station(monkeypatch, OtherStation(rate_hz=0, every_s=0.0, start_s=3.0, sysid=250, compid=190, pilot_hz=10.0))
    code, m, events, out = dry_run(tmp_path, 8.0, capsys)
    assert code == 0 and out.startswith("mission complete"), out
    assert any("sysid 250" in e for e in events), events
