"""Figure 1: the vehicle's heartbeat is lost → neutral within one control period of detection,
no motion until the operator restarts, and without relying on the vehicle's own failsafe.

The link is silenced with the fault injector's ``drop=T:D`` (T on the clock from the first
byte; the simulator is a stock vehicle booting from power-on, so the mission starts ~6 s in:
its EKF is valid at ~5.4 s (the compass alignment), then streams and arming)."""

import numpy as np

from .conftest import at_mission_time, fly_sim, is_neutral

# clock time from the first byte, for mission t ~ 6 s: the mission starts at 6.0 s from the first
# byte on the fresh boot (8.0 s was mission t 2.00 s), so 6 s + 6 s (was 8.0 when the mission
# started ~2 s in on a vehicle already booted at t = 0)
DROP_AT_S = 12.0


def _detection(fl):
    m = fl.mission
    (t_det,) = [t for t, s in m.supervisor.events if "heartbeat lost" in s][:1]
    return t_det


def test_both_ways_silent_neutral_in_one_period_latched_until_operator_restart(profile):
    # 2.6 s of silence both ways: longer than our 2 s heartbeat timeout, shorter than the
    # vehicle's 3 s pilot-input failsafe, so only our own supervisor can have acted.
    prof = profile(mission__duration_s=20.0)
    period = 1.0 / prof.loop.rate_hz
    timeout = prof.safety.heartbeat_timeout_s
    restart_t_m = 14.0
    restarted = {}

    async def operator(fl):
        await at_mission_time(fl, restart_t_m)
        restarted["t"] = fl.clock.now()
        fl.mission.supervisor.reset()  # the operator's restart

    fl = fly_sim(prof, faults=f"drop={DROP_AT_S}:2.6", operator=operator)
    m, tr = fl.mission, fl.transport
    t_drop = tr.t0 + DROP_AT_S
    t_det = _detection(fl)
    # newest heartbeat before the drop: the detection is timeout after it, within one period
    t_last_hb = max(t for t in fl.hb_rx if t < t_drop)
    delay = t_det - (t_last_hb + timeout)
    mcs = fl.manual_controls()
    first_neutral = min(t for t, mc in mcs if t >= t_det and is_neutral(mc))
    latched = [(t, mc) for t, mc in mcs if t_det <= t < restarted["t"]]
    after = [(t, mc) for t, mc in mcs if t >= restarted["t"] + period]
    tv, depth, armed, fs, pwm = fl.truth_arrays()
    t_fs_pilot = t_drop + fl.vehicle.params.get("FS_PILOT_TIMEOUT")  # earliest the vehicle could act
    t_fs_gcs = t_drop + fl.vehicle.params.get("FS_GCS_TIMEOUT")
    print(f"\nFIG 1a heartbeat lost (link silent both ways {DROP_AT_S:.1f}-{DROP_AT_S + 2.6:.1f} s from first byte; "
          f"mission t {t_drop - m.t_start:.2f} s): last heartbeat at {t_last_hb - m.t_start:.2f} s, detected at "
          f"{t_det - m.t_start:.2f} s = timeout {timeout:g} s + {delay * 1e3:.1f} ms (period {period * 1e3:.0f} ms); "
          f"first neutral sent {1e3 * (first_neutral - t_det):.1f} ms after detection; vehicle's own failsafes "
          f"would act at >= {t_fs_pilot - m.t_start:.2f} s (pilot input) / {t_fs_gcs - m.t_start:.2f} s (GCS), "
          f"ours {t_fs_pilot - first_neutral:.2f} s earlier; {len(latched)} neutral commands while latched "
          f"(link back at {t_drop + 2.6 - m.t_start:.1f} s), motion resumed after the operator restart at "
          f"{restart_t_m:g} s; injector {tr.counters()}")
    assert 0.0 < delay <= period + 1e-9
    assert first_neutral == t_det  # the very step that detects it sends neutral
    assert latched and all(is_neutral(mc) for _, mc in latched), "motion commanded before the operator restart"
    assert any(t >= t_drop + 2.6 for t, _ in latched)  # still neutral after heartbeats came back
    assert first_neutral < t_fs_pilot < t_fs_gcs
    flying = (tv > m.t_start) & (tv < m.t_start + prof.mission.duration_s)
    assert not fs.any() and armed[flying].all(), "the vehicle's own failsafe acted"
    assert sum(not is_neutral(mc) for _, mc in after) > 0.9 * len(after), "no motion after the restart"
    assert fl.res.reason == "mission complete"


def test_vehicle_to_app_silent_our_neutral_reaches_the_thrusters_before_any_vehicle_failsafe(profile):
    # Only the vehicle → app direction goes silent (6 s): our commands still arrive, so the
    # thrusters show what OUR supervisor did; the vehicle never times out on us.
    prof = profile(mission__duration_s=18.0)
    period = 1.0 / prof.loop.rate_hz
    fl = fly_sim(prof, faults=f"rx.drop={DROP_AT_S}:6")
    m = fl.mission
    t_det = _detection(fl)
    tv, depth, armed, fs, pwm = fl.truth_arrays()
    neutral_pwm = np.all(pwm == 1500, axis=1)
    moving_before = ~neutral_pwm[(tv > m.t_start + 1.0) & (tv < t_det)]
    window = (tv >= t_det + period) & (tv <= fl.transport.t0 + DROP_AT_S + 6.0)
    t_first_neutral_pwm = tv[(tv >= t_det) & neutral_pwm][0]
    print(f"\nFIG 1b rx silent: detected at {t_det - m.t_start:.2f} s; thrusters at 1500 us "
          f"{1e3 * (t_first_neutral_pwm - t_det):.0f} ms later and for the rest of the silence "
          f"({window.sum()} vehicle ticks); vehicle failsafe ever active: {bool(fs.any())}; "
          f"reason {fl.res.reason!r}")
    assert moving_before.mean() > 0.5  # the thrusters were working before
    assert t_first_neutral_pwm - t_det <= period + 0.011  # one period + one vehicle tick
    assert neutral_pwm[window].all()
    assert not fs.any() and armed[(tv > m.t_start) & (tv < t_det + 5.0)].all()
    assert "heartbeat lost" in fl.res.reason

