"""The stream guard (gcs.runtime.streams) and the supervisor's hysteresis and rate check
(gcs.safety) on crafted sequences: pure, time as an argument."""

from __future__ import annotations

import math
import random

import pytest

from gcs.link.rates import RateMeter
from gcs.profile import SafetyConfig
from gcs.runtime.streams import Observation, StreamGuard
from gcs.safety import Hysteresis, RateReading, Supervisor

OTHERS = "another station is setting stream rates (GCS sysid 255 compid 230)"


def obs(name="ATTITUDE", asked=50.0, rate=50.0, gap=0.0, asked_at=0.0, seen_for=10.0):
    return Observation(name, asked, asked_at, rate, gap, seen_for)


# -- the rate meter's short window and gap ---------------------------------------------------
def test_meter_short_window_sees_a_drop_sooner_and_gap_is_vehicle_time():
    m = RateMeter(window_s=2.0)
    for k in range(250):  # 50 Hz for 5 s
        m.observe("ATTITUDE", k / 50.0, k / 50.0)
    last = 249 / 50.0
    for k in range(1, 2):  # then 4 Hz: one sample 0.25 s later
        m.observe("ATTITUDE", last + 0.25 * k, last + 0.25 * k)
    now = last + 0.3
    assert m.rate_hz("ATTITUDE", now, window_s=0.5) < 25.0 < m.rate_hz("ATTITUDE", now)
    assert m.gap_s("ATTITUDE", now) == pytest.approx(0.05)
    assert m.gap_s("DEPTH", now) == math.inf and m.seen_for_s("ATTITUDE", now) == pytest.approx(now)


# -- the guard ------------------------------------------------------------------------------
def test_a_full_rate_stream_is_left_alone_even_with_repeated_readings():
    g = StreamGuard()
    # a 10 Hz Bar30 repeated in a 50 Hz SCALED_PRESSURE2: it arrives at 50 Hz, as asked
    for k in range(100):
        step = g.decide(2.0 + 0.05 * k, [obs("SCALED_PRESSURE2", rate=50.0, gap=0.01)], OTHERS)
        assert step.resend == () and step.note is None
    assert g.resends == 0


def test_a_gap_of_four_intervals_is_resent_at_once_then_at_most_once_a_second():
    g = StreamGuard()
    assert g.decide(5.0, [obs(gap=0.07)], OTHERS).resend == ()  # 3.5 intervals: not yet
    assert g.decide(5.05, [obs(gap=0.09)], OTHERS).resend == ("ATTITUDE",)
    for k in range(1, 20):  # still low: not again within a second
        assert g.decide(5.05 + 0.05 * k, [obs(rate=4.0, gap=0.2)], OTHERS).resend == ()
    assert g.decide(6.05, [obs(rate=4.0, gap=0.2)], OTHERS).resend == ("ATTITUDE",)
    assert g.resends == 2


def test_one_note_per_episode_with_every_message_low_at_its_start():
    g = StreamGuard()
    notes = []
    for k in range(200):  # 10 s at 20 Hz: low from 1 s to 4 s, good, low again from 8 s
        t = 0.05 * k
        low = 1.0 <= t < 4.0 or t >= 8.0
        att = obs(rate=4.0 if low else 50.0, gap=0.2 if low else 0.0)
        # the depth stream's gap shows a little later, inside the same episode
        dep = obs("SCALED_PRESSURE2", rate=4.0 if low and t >= 1.1 else 50.0, gap=0.0)
        step = g.decide(t, [att, dep], OTHERS)
        if step.note:
            notes.append((t, step.note))
    assert [t for t, _ in notes] == [pytest.approx(1.3), pytest.approx(8.3)]
    assert notes[0][1] == ("stream rates: ATTITUDE at 4 Hz (asked 50), SCALED_PRESSURE2 at 4 Hz (asked 50): "
                           f"{OTHERS}; re-sending SET_MESSAGE_INTERVAL")
    assert g.episodes == 2


def test_a_stream_just_requested_or_never_started_is_not_judged():
    g = StreamGuard()
    assert g.decide(0.5, [obs(rate=0.0, gap=0.5, asked_at=0.0)], OTHERS).resend == ()  # settling
    assert g.decide(5.0, [obs(rate=0.0, gap=math.inf, seen_for=0.0)], OTHERS).resend == ()  # booting
    assert g.decide(5.0, [obs(rate=0.0, gap=1.0, seen_for=3.0)], OTHERS).resend == ("ATTITUDE",)


# -- hysteresis ------------------------------------------------------------------------------
@pytest.mark.parametrize("enter,leave,hold", [(1, 1, 0.0), (2, 10, 0.0), (3, 5, 0.4)])
def test_hysteresis_never_toggles_faster_than_it_allows(enter, leave, hold):
    rng = random.Random(7)
    h = Hysteresis(enter, leave)
    dt = 0.02
    history: list[bool] = []
    changes = 0
    for k in range(5000):
        t = k * dt
        bad = rng.random() < 0.4
        was = h.bad
        now = h.update(t, bad, hold)
        history.append(bad)
        if now != was:
            changes += 1
            run = history[-(enter if now else leave):]
            assert len(run) == (enter if now else leave) and all(b == now for b in run)
            if not now:  # left: no bad check within hold_s
                last_bad = max((i for i, b in enumerate(history) if b), default=-10**9)
                assert t - last_bad * dt >= hold - 1e-9
    assert changes > 0


def test_attitude_at_4hz_is_stale_once_and_stays_stale():
    """The issue's flapping: 4 Hz attitude at a 50 Hz loop with a 0.2 s limit toggled
    "attitude stale" / "ok" four times a second. Now: one event, then it holds."""
    sup = Supervisor(SafetyConfig(attitude_stale_s=0.2, depth_frozen_s=math.inf))
    states = []
    for k in range(500):  # 10 s of checks at 50 Hz; attitude at 4 Hz (ages 0 .. 0.25 s)
        t = k * 0.02
        states.append(sup.check(t, 0.1, 0.05, t % 0.25, 0.5).state)
    assert [s for _, s in sup.events] == ["attitude stale"]
    # 50 Hz again: fresh after stale_leave_periods checks and twice the limit
    t_back = 10.0
    for k in range(100):
        d = sup.check(t_back + k * 0.02, 0.1, 0.05, 0.01, 0.5)
        if d.ok:
            break
    # the last stale check was at 9.98 s (age 0.23 s): fresh 0.4 s after it, not sooner
    assert k == 19 and [s for _, s in sup.events] == ["attitude stale", "ok"]


# -- the rate check --------------------------------------------------------------------------
def rate_run(sup, rates_hz, t0=0.0, dt=0.02, message="ATTITUDE"):
    out = []
    for k, r in enumerate(rates_hz):
        t = t0 + k * dt
        out.append(sup.check(t, 0.1, 0.05, 0.01, 0.5, rates=[RateReading("attitude", message, r, OTHERS)]))
    return out


def test_below_the_minimum_holds_the_axes_then_stops_once_with_the_reason():
    sup = Supervisor(SafetyConfig(depth_frozen_s=math.inf))  # min attitude 25 Hz, restore 3 s
    rate_run(sup, [50.0] * 50)
    ds = rate_run(sup, [4.0] * 250, t0=1.0)
    assert ds[0].ok and not ds[1].mask[5] and ds[1].state == "ATTITUDE below 25 Hz"  # after 2 checks
    assert ds[1].mask[2]  # heave is not the attitude's
    latched = [k for k, d in enumerate(ds) if d.latched]
    assert latched[0] == 1 + 150  # 3 s after entering
    assert not ds[latched[0]].mask.any()
    reason = f"ATTITUDE at 4 Hz for 3 s, below 25 Hz: {OTHERS}"
    assert sup.latched_reason == reason
    assert [s for _, s in sup.events] == ["ATTITUDE below 25 Hz", reason]  # the reason once


def test_a_rate_hovering_at_the_minimum_does_not_flap():
    sup = Supervisor(SafetyConfig(depth_frozen_s=math.inf, rate_restore_s=1e9))
    rng = random.Random(3)
    rate_run(sup, [rng.uniform(20.0, 30.0) for _ in range(2000)])
    states = [s for _, s in sup.events]
    assert states == ["ATTITUDE below 25 Hz"], states  # in, and not out until 31.25 Hz
    rate_run(sup, [32.0] * 20, t0=100.0)
    assert [s for _, s in sup.events] == ["ATTITUDE below 25 Hz", "ok"]


def test_a_zero_minimum_turns_the_rate_check_off():
    sup = Supervisor(SafetyConfig(depth_frozen_s=math.inf, min_attitude_rate_hz=0.0))
    assert all(d.ok for d in rate_run(sup, [0.5] * 300))
