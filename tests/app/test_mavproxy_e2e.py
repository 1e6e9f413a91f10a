"""``python -m sitl`` <-> MAVProxy (its default settings) <-> ``gcs run``, in real processes and
real time (issue 13). MAVProxy asks every stream for 4 Hz (REQUEST_DATA_STREAM) when it
connects and every 15 s after; on ArduSub (and the simulator) that overrides our
SET_MESSAGE_INTERVALs. The app must undo it, say so, and track as if alone.

Marked ``mavproxy`` (and ``slow``): ``python -m pytest -m mavproxy`` runs it alone. ~45 s.
"""

from __future__ import annotations

import json
import os
import shutil
import socket
import subprocess
import sys

import pytest

from tests.standalone import ROOT, start_sitl

pytest.importorskip("MAVProxy", reason="MAVProxy is in the dev extra: pip install -e '.[dev]'")

TUNED = ROOT / "profiles" / "tuned-smcft-50hz.yaml"
DURATION_S = 40.0


def free_udp_port() -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def stop(proc: subprocess.Popen | None) -> None:
    if proc is not None and proc.poll() is None:
        proc.terminate()
        try:
            proc.wait(10)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait()


@pytest.mark.slow
@pytest.mark.mavproxy
def test_gcs_run_behind_mavproxy_defaults_tracks_and_names_what_it_undid(tmp_path):
    mavproxy = shutil.which("mavproxy.py")
    assert mavproxy, "mavproxy.py not on PATH although MAVProxy is installed"
    sim, port = start_sitl("--booted")
    udp = free_udp_port()
    app = proxy = None
    try:
        # the app listens first (it waits for the vehicle's heartbeat), then MAVProxy connects
        app = subprocess.Popen(
            [sys.executable, "-m", "gcs", "run", str(TUNED), "--connect", f"udpin:127.0.0.1:{udp}",
             "--out", str(tmp_path / "runs"), "--quiet", "--set", f"mission.duration_s={DURATION_S:g}",
             "--set", "connection.heartbeat_timeout_s=30"],
            cwd=ROOT, stdin=subprocess.DEVNULL, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        # MAVProxy as a user starts it (default stream rate 4 Hz), without a terminal (CI)
        proxy = subprocess.Popen(
            [sys.executable, mavproxy, f"--master=tcp:127.0.0.1:{port}", f"--out=udp:127.0.0.1:{udp}",
             "--daemon", "--no-state"],
            cwd=tmp_path, stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
            env=dict(os.environ, HOME=str(tmp_path)))
        out, err = app.communicate(timeout=DURATION_S + 60)
    finally:
        stop(app)
        stop(proxy)
        stop(sim)
    assert app.returncode == 0 and out.startswith("mission complete"), (out, err[-2000:])
    (run_dir,) = (tmp_path / "runs").iterdir()
    m = json.loads((run_dir / "metrics.json").read_text())
    events = (run_dir / "events.log").read_text()
    depth, yaw = m["axes"]["depth"], m["axes"]["yaw"]
    print(f"\nMAVProxy defaults: depth RMSE {depth['rmse_m'] * 100:.2f} cm, heading RMSE {yaw['rmse_deg']:.2f} deg "
          f"after t_b; {len(m['safety_events'])} safety events; re-sent {m['link']['rate_resends']}; "
          f"rates {m['link']['rates_hz']}")
    assert depth["rmse_from_s"] == pytest.approx(5.0, abs=0.1)  # the window starts at t_b
    assert depth["rmse_m"] <= 0.01 and yaw["rmse_deg"] <= 0.5
    undone = [line for line in events.splitlines() if "stream rates:" in line]
    assert undone and all("ATTITUDE at" in line and "(asked 50)" in line and "re-sending SET_MESSAGE_INTERVAL" in line
                          for line in undone), events
    assert len(undone) <= DURATION_S / 15 + 2  # one line per change MAVProxy made, not per re-send
    assert m["link"]["rates_hz"]["ATTITUDE"]["seen_hz"] >= 45.0
    assert len(m["safety_events"]) <= 4, m["safety_events"]  # no flapping (before: 263)
