"""Figure 2: depth frozen (the sensor repeats its value) or stale (> 0.5 s old) → heave
neutral, reported; the other axes keep working."""

import csv
import dataclasses
import math

import numpy as np
import pytest

from gcs.link.codec import Codec, mavlink
from gcs.profile import SafetyConfig
from gcs.safety import Supervisor

from .conftest import fly_sim, frames_of

Z, YAW = 2, 5
FAULT_AT_S = 8.0  # mission time


def test_supervisor_frozen_and_stale_depth_closed_form():
    lim = SafetyConfig(depth_frozen_s=1.0, depth_stale_s=0.5)
    sup = Supervisor(lim)
    dt = 0.02
    ts = np.arange(0.0, 4.0, dt)
    masked = []
    for t in ts:
        # moving until 1 s, then stuck at the same value; moving again from 3 s
        depth = 0.5 + 0.1 * math.sin(t) if (t < 1.0 or t >= 3.0) else 0.5 + 0.1 * math.sin(1.0 - dt)
        d = sup.check(t, 0.1, 0.05, 0.05, depth)
        masked.append((t, not d.mask[Z], d.state, d.mask[YAW]))
    frozen_from = min(t for t, m, s, _ in masked if m)
    print(f"\nFIG 2 supervisor: value stuck from {1.0 - dt:.2f} s, heave neutral from {frozen_from:.2f} s "
          f"(depth_frozen_s = 1.0), released at 3.00 s when it moves")
    # the last distinct value was seen at 1 - dt; frozen when strictly more than 1 s later
    assert frozen_from == pytest.approx(1.0 - dt + 1.0 + dt, abs=1e-9)
    assert all(("depth frozen" in s) == m for t, m, s, _ in masked)
    assert all(y for *_, y in masked)  # yaw untouched
    assert not any(m for t, m, *_ in masked if t >= 3.0)
    # stale: 0.5 s is still fresh, a hair more is not; a non-finite depth counts as stale
    sup = Supervisor(dataclasses.replace(lim, stale_enter_periods=1))  # judged at the first check
    assert sup.check(0.0, 0.1, 0.5, 0.05, 0.3).mask[Z]
    d = sup.check(0.02, 0.1, 0.5 + 1e-6, 0.05, 0.31)
    assert not d.mask[Z] and d.state == "depth stale"
    d = sup.check(0.04, 0.1, 0.01, 0.05, math.nan)
    assert not d.mask[Z] and "depth stale" in d.state
    assert sup.limit_heave(None, 10.0) == 0.0


def _rewriter(kind, frozen_s):
    """rx hook: from mission time FAULT_AT_S freeze the depth sensor's reading, or drop it.

    The tuned profile takes depth from SCALED_PRESSURE2 (the Bar30 of a stock vehicle), so
    the fault is on that message: its press_abs held at the first value after FAULT_AT_S
    (frozen), or the message dropped (stale)."""
    codec = Codec(1, 1)  # re-encode as the vehicle; the app's Link ignores sequence gaps
    held = {}

    def hook(clock, mission, data):
        if mission is None or mission.t_start is None or clock.now() - mission.t_start < FAULT_AT_S:
            return data
        out = []
        for msg, raw in frames_of(data):
            if msg.get_type() != "SCALED_PRESSURE2":
                out.append(raw)
                continue
            if kind == "stale":
                continue
            p = held.setdefault("press_abs", msg.press_abs)
            out.append(codec.encode(mavlink.MAVLink_scaled_pressure2_message(
                msg.time_boot_ms, p, msg.press_diff, msg.temperature, msg.temperature_press_diff)))
        return b"".join(out)

    return hook


@pytest.mark.parametrize("kind", ["frozen", "stale"])
def test_e2e_heave_neutral_and_reported(profile, tmp_path, kind):
    frozen_s = 1.0
    # (the depth rate check off: a dropped stream would also stop the mission after rate_restore_s)
    prof = profile(mission__duration_s=14.0, safety__depth_frozen_s=frozen_s, safety__min_depth_rate_hz=0.0)
    period = 1.0 / prof.loop.rate_hz
    limit = frozen_s if kind == "frozen" else prof.safety.depth_stale_s
    fl = fly_sim(prof, rx_hook=_rewriter(kind, frozen_s), out_dir=tmp_path)
    rows = list(csv.DictReader((fl.res.run_dir / "telemetry.csv").read_text().splitlines()))
    t = np.array([float(r["t_s"]) for r in rows])
    tau_z = np.array([float(r["tau_z_n"]) for r in rows])
    tau_yaw = np.array([float(r["tau_yaw_nm"]) for r in rows])
    word = f"depth {kind}"
    flagged = np.array([word in r["safety"] for r in rows])
    t_flag = t[flagged][0]
    events = fl.res.metrics["safety_events"]
    log = (fl.res.run_dir / "events.log").read_text()
    # the fault starts with the first depth sample after FAULT_AT_S (50 Hz stream: <= 1 period);
    # the limit is exceeded strictly, at the step after it is reached (<= 1 more period)
    print(f"\nFIG 2 {kind} depth from t = {FAULT_AT_S:g} s: '{word}' and heave 0 N from t = {t_flag:.2f} s "
          f"(limit {limit:g} s, delay {t_flag - FAULT_AT_S:.2f} s); yaw torque still |tau| max "
          f"{np.abs(tau_yaw[flagged]).max():.2f} N m; events {events}")
    assert not flagged[t < FAULT_AT_S].any() and np.abs(tau_z[t < FAULT_AT_S]).max() > 0
    assert FAULT_AT_S + limit - 0.02 - 1e-9 <= t_flag <= FAULT_AT_S + limit + 2 * period + 1e-9
    assert flagged[t >= t_flag].all() and (tau_z[t >= t_flag] == 0.0).all()
    assert np.abs(tau_yaw[t >= t_flag]).max() > 0  # heading still controlled
    assert any(word in e["state"] for e in events) and f"safety: {word}" in log
