"""Figure 6: ``kill -9`` of ``gcs run`` mid-mission → telemetry.csv and mission.tlog are
readable up to the last 0.2 s, and the (simulated) vehicle goes to its own pilot-input
failsafe as ArduSub would (FS_PILOT_INPUT = 2: "Lost manual control", disarm, 3 s after the
last MANUAL_CONTROL).

Real processes, real time: ``python -m sitl`` on a loopback TCP port, ``python -m gcs run``
against it, SIGKILL ~6 s into the mission, a second MAVLink client watching the vehicle."""

import csv
import io
import os
import signal
import subprocess
import sys
import time

import pytest
from pymavlink import mavutil

from gcs.link.codec import use_mavlink2
from tests.standalone import start_sitl

from .conftest import ROOT, TUNED

use_mavlink2()  # mavutil reads the tlog below: MAVLink 2 and the ardupilotmega dialect, pinned

KILL_AT_S = 6.0  # mission time
MARGIN_S = 0.3  # scheduling noise on a shared machine, on top of the 0.2 s flush period


def _csv_rows(path):
    """Complete rows of a CSV that may end in a partial line."""
    text = path.read_text(encoding="utf-8", errors="replace")
    if not text.endswith("\n"):
        text = text[: text.rfind("\n") + 1]  # drop the incomplete last line
    rows = list(csv.DictReader(io.StringIO(text)))
    return rows


def _tlog(path):
    """Every message of a tlog with its timestamp (s, Unix); reads to the end or raises."""
    mlog = mavutil.mavlink_connection(str(path), robust_parsing=True)
    out = []
    while (msg := mlog.recv_match()) is not None:
        if msg.get_type() != "BAD_DATA":
            out.append((msg._timestamp, msg))
    return out


@pytest.mark.slow
def test_kill9_leaves_readable_logs_and_the_vehicle_fails_safe_on_its_own(tmp_path):
    sim, port = start_sitl()
    app = watch = None
    try:
        url = f"tcp:127.0.0.1:{port}"
        app = subprocess.Popen([sys.executable, "-m", "gcs", "run", str(TUNED), "--connect", url, "--out",
                                str(tmp_path), "--quiet", "--set", "mission.duration_s=30"], cwd=ROOT,
                               stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
        # a second client on its own link: it only listens
        watch = mavutil.mavlink_connection(url, source_system=254, autoreconnect=False)
        csv_path = None
        deadline = time.monotonic() + 40
        while time.monotonic() < deadline:
            runs = list(tmp_path.glob("*/telemetry.csv"))
            if runs:
                csv_path = runs[0]
                rows = _csv_rows(csv_path)
                if rows and float(rows[-1]["t_s"]) >= KILL_AT_S - 0.2:
                    break
            assert app.poll() is None, app.stderr.read().decode()
            watch.recv_match(blocking=False)  # keep the watcher's socket drained
            time.sleep(0.02)
        else:
            pytest.fail("the mission never reached its kill time")
        kill_wall = time.time()
        os.kill(app.pid, signal.SIGKILL)
        app.wait(timeout=10)

        # the vehicle, watched for its own failsafe
        armed_seen, disarmed_at, lost_text_at = None, None, None
        t_end = time.monotonic() + 8.0
        while time.monotonic() < t_end and (disarmed_at is None or lost_text_at is None):
            msg = watch.recv_match(type=["HEARTBEAT", "STATUSTEXT"], blocking=True, timeout=0.5)
            if msg is None:
                continue
            if msg.get_type() == "HEARTBEAT" and msg.type == mavutil.mavlink.MAV_TYPE_SUBMARINE:
                armed = bool(msg.base_mode & mavutil.mavlink.MAV_MODE_FLAG_SAFETY_ARMED)
                if armed:
                    armed_seen = True
                elif armed_seen and disarmed_at is None:
                    disarmed_at = time.time()
            elif msg.get_type() == "STATUSTEXT" and "Lost manual control" in msg.text and lost_text_at is None:
                lost_text_at = time.time()

        rows = _csv_rows(csv_path)
        msgs = _tlog(csv_path.parent / "mission.tlog")
        ours = [(t, m) for t, m in msgs if m.get_type() == "MANUAL_CONTROL" and m.get_srcSystem() == 255]
        moving = [(t, m) for t, m in ours if (m.x, m.y, m.z, m.r) != (0, 0, 500, 0)]
        t_start_wall = moving[0][0]  # the loop's first step (arming sends one neutral before it)
        kill_t_m = kill_wall - t_start_wall
        last_t_s = float(rows[-1]["t_s"])
        last_mc = ours[-1][0]
        print(f"\nFIG 6 kill -9 at mission t = {kill_t_m:.2f} s: telemetry.csv has {len(rows)} complete rows up to "
              f"t = {last_t_s:.2f} s ({1e3 * (kill_t_m - last_t_s):.0f} ms lost); mission.tlog parsed to the end, "
              f"{len(msgs)} messages, last {1e3 * (kill_wall - msgs[-1][0]):.0f} ms before the kill, last "
              f"MANUAL_CONTROL {1e3 * (kill_wall - last_mc):.0f} ms before; vehicle: 'Lost manual control' "
              f"{(lost_text_at or float('nan')) - last_mc:.2f} s and disarmed "
              f"{(disarmed_at or float('nan')) - last_mc:.2f} s "
              f"after our last command (FS_PILOT_TIMEOUT 3 s)")
        assert kill_t_m >= KILL_AT_S - 0.5
        assert kill_t_m - 0.2 - MARGIN_S <= last_t_s <= kill_t_m + 0.05
        assert kill_wall - msgs[-1][0] <= 0.2 + MARGIN_S
        assert armed_seen, "the watcher never saw the vehicle armed"
        assert lost_text_at is not None and disarmed_at is not None, "the vehicle did not fail safe"
        assert 3.0 - 0.3 <= disarmed_at - last_mc <= 3.0 + 1.5
    finally:
        for p in (app, sim):
            if p is not None and p.poll() is None:
                p.send_signal(signal.SIGINT if p is sim else signal.SIGKILL)
                try:
                    p.wait(timeout=10)
                except subprocess.TimeoutExpired:
                    p.kill()
        if watch is not None:
            watch.close()
