"""A depth sensor that turns bad mid-mission, on the simulator's Bar30 faults (dry runs, the
tuned 50 Hz profile: depth from SCALED_PRESSURE2 through the Kalman filter): noisy, frozen,
a run of spikes or a jump each end in heave neutral with one reason, in events.log and the
step record; a single spike is not used and the flight goes on."""

from __future__ import annotations

import csv

import numpy as np
import pytest

from gcs.runtime.runner import dry_run

FAULT_S = 14.0  #: simulated time of the fault: ~8 s into the mission (armed at ~6 s)
DURATION_S = 14.0


def _fly(paper_profile, tmp_path, **sensors):
    prof = paper_profile("tuned-smcft-50hz.yaml", mission={"duration_s": DURATION_S}, sim={"sensors": sensors})
    res = dry_run(prof, out_dir=tmp_path)
    assert res.run_dir is not None
    events = [line.split("safety: ", 1)[1] for line in (res.run_dir / "events.log").read_text().splitlines()
              if "safety: " in line]
    rows = list(csv.DictReader((res.run_dir / "telemetry.csv").read_text().splitlines()))
    return res, events, rows


@pytest.mark.parametrize("fault, reason", [
    ({"depth_noisy_from_s": FAULT_S}, "depth noisy"),
    ({"depth_frozen_from_s": FAULT_S}, "depth frozen"),
    ({"depth_spike_from_s": FAULT_S, "depth_spike_rate_hz": 10.0}, "depth noisy"),  # every reading
    ({"depth_offset_from_s": FAULT_S, "depth_offset_m": 0.1}, "depth jumped (+10 cm"),
])
def test_a_sensor_turned_bad_ends_in_heave_neutral_with_one_reason(paper_profile, tmp_path, fault, reason):
    res, events, rows = _fly(paper_profile, tmp_path, **fault)
    assert res.reason == "mission complete"
    assert len(events) == 1 and events[0].startswith(reason), events  # one reason, and it stays
    states = [r["safety"] for r in rows]
    first = states.index(events[0])
    assert set(states[:first]) == {"ok"} and set(states[first:]) == {events[0]}
    t = np.array([float(r["t_s"]) for r in rows])
    mission_fault_s = FAULT_S - res.mission.t_start  # (the dry run's clock is the simulator's)
    limit = 3.2 if reason == "depth frozen" else 1.0  # safety.depth_frozen_s 3 s; a few readings
    assert mission_fault_s - 0.1 <= t[first] <= mission_fault_s + limit, (t[first], mission_fault_s)
    tau_z = np.array([float(r["tau_z_n"]) for r in rows])
    assert np.all(tau_z[first:] == 0.0) and np.any(tau_z[:first] != 0.0)  # heave neutral from then on
    yaw = np.array([float(r["tau_yaw_nm"]) for r in rows])
    assert np.any(yaw[first:] != 0.0)  # the other axes keep working


def test_one_spike_is_not_used_and_the_flight_goes_on(paper_profile, tmp_path):
    spike = {"depth_spike_from_s": FAULT_S, "depth_spike_rate_hz": 10.0, "depth_spike_count": 1,
             "depth_spike_size_m": 0.3}
    res, events, rows = _fly(paper_profile, tmp_path / "spike", **spike)
    assert res.reason == "mission complete" and events == []
    health = res.mission.plan.estimator.health
    assert health is not None and health.rejected == 1 and health.fault is None
    _, _, clean = _fly(paper_profile, tmp_path / "clean")
    est = np.array([float(r["depth_est_m"]) for r in rows])
    ref = np.array([float(r["depth_est_m"]) for r in clean])
    n = min(len(est), len(ref))
    assert np.abs(est[:n] - ref[:n]).max() < 0.005  # the estimate never saw the 30 cm
    # the same spike used: the filter's estimate is thrown by centimetres
    off = {"health": {"spike_sigma": float("inf"), "noisy_ratio": float("inf")}}
    used = dry_run(paper_profile("tuned-smcft-50hz.yaml", mission={"duration_s": DURATION_S},
                                 sim={"sensors": spike}, estimator=off), out_dir=tmp_path / "used")
    assert used.run_dir is not None
    hit = np.array([float(r["depth_est_m"]) for r in csv.DictReader(
        (used.run_dir / "telemetry.csv").read_text().splitlines())])
    assert np.abs(hit[:n] - ref[:n]).max() > 0.01


@pytest.mark.parametrize("depth_path", ["differentiator", "kalman"])
def test_the_estimator_keeps_a_spike_and_its_repeats_out(paper_profile, depth_path):
    """A descent at 0.2 m/s read at 10 Hz in 50 Hz messages, one reading 30 cm off: on either
    path the estimate stays close to the same descent without it (not 30 cm off)."""
    from gcs.runtime.build import build_estimator
    from gcs.runtime.telemetry import Measurement
    from gcs.vehicle import Sample

    # (no IMU here: the filter's motion model is its no-IMU spread, 2 m/s^2 for this test)
    prof = paper_profile("tuned-smcft-50hz.yaml", estimator={"depth": depth_path, "imu": "none",
                                                             "accel_noise_no_imu": 2.0})

    def fly(spike_m):
        est = build_estimator(prof)
        out = []
        for k in range(150):
            t = 0.02 * k
            z = 0.5 + 0.02 * (k // 5) + (spike_m if k // 5 == 20 else 0.0)  # the Bar30's 10 Hz value
            out.append(est.update(Measurement(t, Sample(z, t, t), None, None, False, 0.0, 0.0, None)).eta[2])
        return est, np.array(out)

    est, spiked = fly(0.3)
    _, clean = fly(0.0)
    assert est.health is not None and est.health.rejected == 1 and est.health.fault is None
    # the differentiator path holds the last reading used for the spike's 0.1 s (one 2 cm step
    # of the descent); the filter predicts through it
    assert np.abs(spiked - clean).max() <= (0.02 + 1e-9 if depth_path == "differentiator" else 0.005)
