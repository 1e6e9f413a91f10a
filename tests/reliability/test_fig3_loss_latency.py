"""Figure 3: 30 % frame loss and 200 ms latency both ways → the mission runs to its end
(tracking degraded by a measured amount, or neutral held by the supervisor), never a
runaway: the simulator's TRUE depth stays inside the profile's envelope."""

import numpy as np

from gcs.runtime.mission import MissionError

from .conftest import fly_sim, frames_of

SPEC = "loss=0.3,latency_ms=200"


def _in_range(mc):
    i16 = all(-32768 <= v <= 32767 for v in (mc.x, mc.y, mc.z, mc.r))
    return i16 and abs(mc.s) <= 400 and abs(mc.t) <= 400


RUNS = {}


def _flight(prof, spec):
    """One 20 s flight per spec, shared by the tests of this module (fault seed 2: a seed on
    which the mission gets through its start-up commands; most do not yet, see below)."""
    if spec not in RUNS:
        fl = fly_sim(prof, faults=spec, fault_seed=2) if spec else fly_sim(prof)
        m = fl.mission
        tv, depth, *_ = fl.truth_arrays()
        during = (tv >= m.t_start) & (tv <= m.t_start + prof.mission.duration_s)
        RUNS[spec] = {"fl": fl, "rmse": fl.res.metrics["axes"]["depth"]["rmse_m"],
                      "yaw": fl.res.metrics["axes"]["yaw"]["rmse_deg"], "dmin": depth[during].min(),
                      "dmax": depth[during].max(), "above": float(np.mean(depth[during] > prof.safety.max_depth_m)),
                      "reason": fl.res.reason, "latched": m.supervisor.latched_reason}
    return RUNS[spec]


def test_loss_and_latency_degrade_tracking_by_a_measured_amount(profile):
    prof = profile(mission__duration_s=20.0)
    lo, hi = prof.safety.min_depth_m, prof.safety.max_depth_m
    print(f"\nFIG 3 (tuned 50 Hz, 20 s, fault seed 2; envelope [{lo:g}, {hi:g}] m, pool floor 1.0 m)")
    print(f"  {'faults':<26} {'depth RMSE':>11} {'yaw RMSE':>9} {'true depth':>14} {'>max':>6}  end")
    for spec in ("", "loss=0.3", "latency_ms=200", SPEC):
        r = _flight(prof, spec)
        print(f"  {spec or 'none':<26} {r['rmse'] * 100:8.2f} cm {r['yaw']:5.2f} deg "
              f"{r['dmin']:6.3f}..{r['dmax']:5.3f} m "
              f"{r['above']:6.1%}  {r['reason']}")
    c, f = _flight(prof, ""), _flight(prof, SPEC)
    fl = f["fl"]
    print(f"  injector {fl.transport.counters()}; link {fl.res.metrics['link']}")
    assert c["reason"] == "mission complete"
    assert f["reason"] == "mission complete" or "heartbeat lost" in f["reason"]
    assert f["rmse"] > 5 * c["rmse"]  # a measured degradation, not hidden
    assert all(_in_range(mc) for _, mc in fl.manual_controls())
    assert fl.transport.rx.dropped > 0.25 * fl.transport.rx.frames
    # every delivered frame was delayed (some still in flight at the end)
    assert fl.transport.rx.delayed >= fl.transport.rx.passed


def test_no_runaway_true_depth_stays_in_the_envelope(profile):
    prof = profile(mission__duration_s=20.0)
    f = _flight(prof, SPEC)
    print(f"\nFIG 3 envelope: true depth {f['dmin']:.3f}..{f['dmax']:.3f} m, {f['above']:.1%} of the mission "
          f"beyond max_depth_m {prof.safety.max_depth_m:g}")
    assert prof.safety.min_depth_m <= f["dmin"] and f["dmax"] <= prof.safety.max_depth_m


def test_mission_starts_on_most_seeds_under_30pct_loss(profile):
    prof = profile(mission__duration_s=6.0)
    started, why = 0, []
    for seed in range(8):
        try:
            fly_sim(prof, faults=SPEC, fault_seed=seed)
            started += 1
        except MissionError as exc:
            why.append(f"seed {seed}: {exc}")
    print(f"\nFIG 3b {SPEC}: mission started on {started} of 8 fault seeds; failures: {why}")
    assert started == 8, why


def test_arming_survives_armed_heartbeats_lost_past_the_pilot_timeout(profile):
    """The armed HEARTBEATs lost for 4 s after the vehicle arms (longer than FS_PILOT_TIMEOUT,
    3 s): the app keeps neutral pilot input flowing while it waits, so the vehicle stays armed
    and the mission starts (it used to be disarmed by the pilot failsafe: "timed out waiting
    for armed state", 1 in 20 fault seeds at 30 % loss)."""
    first_armed: list[float] = []

    def drop_armed_heartbeats(clock, mission, data):
        out = b""
        for msg, frame in frames_of(data):
            if msg.get_type() == "HEARTBEAT" and msg.get_srcSystem() == 1 and msg.base_mode & 128:
                first_armed[:] = first_armed or [clock.now()]
                if clock.now() - first_armed[0] < 4.0:
                    continue
            out += frame
        return out

    fl = fly_sim(profile(mission__duration_s=6.0), rx_hook=drop_armed_heartbeats)
    assert first_armed and fl.res.reason == "mission complete"
    t, _, armed, _, _ = fl.truth_arrays()
    assert armed[np.searchsorted(t, t[armed.argmax()] + 3.5)]  # still armed past the timeout


def test_a_lost_yaw_alignment_text_does_not_block_the_start_forever():
    # the app fix behind FIG 3b seed 2: the loss ate both "initial yaw alignment complete"
    # texts (said once per IMU); valid EKF flags for YAW_TEXT_GRACE_S then decide
    from gcs.runtime.readiness import YAW_TEXT_GRACE_S, not_ready
    from tests.app.test_readiness import BOOT, _telemetry_after, ekf

    script = [x for x in BOOT if b"yaw alignment" not in x[1]]
    t_valid = 5.55  # the first valid report of the tlog's script
    reports = [(t_valid + 0.5 * k, ekf(0xE7)) for k in range(1, 5)]
    assert not_ready(_telemetry_after(script + reports, t_valid + YAW_TEXT_GRACE_S - 0.1)) == "yaw alignment"
    assert not_ready(_telemetry_after(script + reports, t_valid + YAW_TEXT_GRACE_S + 0.1)) is None
    # flags that went invalid again restart the wait
    relapse = script + [(6.0, ekf(0)), (6.5, ekf(0xE7)), (7.0, ekf(0xE7))]
    assert not_ready(_telemetry_after(relapse, 7.1)) == "yaw alignment"
