"""RateMeter and StationTable (gcs.link.rates) against counted streams, and their wiring."""

from __future__ import annotations

import pytest

from gcs.link.rates import RateMeter, StationTable


def feed(m: RateMeter, name: str, rate_hz: float, t0: float, t1: float, rx_lag_s: float = 0.0) -> float:
    """Stamp ``name`` at ``rate_hz`` from vehicle time t0 to t1; returns the last stamp."""
    n = round((t1 - t0) * rate_hz)
    t = t0
    for k in range(n):
        t = t0 + k / rate_hz
        m.observe(name, t, t + rx_lag_s)
    return t


def test_steady_stream_reads_its_rate() -> None:
    m = RateMeter(window_s=2.0)
    last = feed(m, "ATTITUDE", 50.0, 0.0, 10.0)
    assert m.rate_hz("ATTITUDE", last) == pytest.approx(50.0, abs=0.6)


def test_rate_drop_is_seen_within_a_window() -> None:
    m = RateMeter(window_s=2.0)
    last = feed(m, "ATTITUDE", 50.0, 0.0, 10.0)
    last = feed(m, "ATTITUDE", 4.0, last + 0.25, last + 0.25 + 3.0)
    assert m.rate_hz("ATTITUDE", last) == pytest.approx(4.0, abs=0.6)


def test_a_fresh_stream_is_not_under_read() -> None:
    m = RateMeter(window_s=2.0)
    last = feed(m, "ATTITUDE", 50.0, 0.0, 0.5)
    assert m.rate_hz("ATTITUDE", last) == pytest.approx(50.0, rel=0.05)


def test_bunching_on_the_link_does_not_change_the_rate() -> None:
    # 50 Hz on the vehicle's clock, delivered in bursts of 10 (TCP coalescing): same rate
    m = RateMeter(window_s=2.0)
    for k in range(500):
        tv = k / 50.0
        m.observe("ATTITUDE", tv, (k // 10) * 0.2 + 0.2)
    assert m.rate_hz("ATTITUDE", 10.0) == pytest.approx(50.0, abs=1.0)


def test_a_stopped_stream_falls_to_zero_even_if_everything_stops() -> None:
    m = RateMeter(window_s=2.0)
    last = feed(m, "ATTITUDE", 50.0, 0.0, 5.0)
    assert m.rate_hz("ATTITUDE", last + 1.0) == pytest.approx(25.0, abs=1.0)
    assert m.rate_hz("ATTITUDE", last + 2.5) == 0.0


def test_unstamped_messages_are_counted_at_vehicle_time() -> None:
    m = RateMeter(window_s=2.0)
    for k in range(100):
        t = k / 10.0
        m.observe("ATTITUDE", t, t)
        if k % 10 == 0:
            m.observe("HEARTBEAT", None, t)
    assert m.rate_hz("HEARTBEAT", 9.9) == pytest.approx(1.0, abs=0.5)


def test_a_reboot_resets_the_window() -> None:
    m = RateMeter(window_s=2.0)
    feed(m, "ATTITUDE", 50.0, 100.0, 110.0)
    m.observe("ATTITUDE", 0.5, 111.0)
    assert m.rate_hz("ATTITUDE", 111.0) == 0.0  # one sample after the reboot, no interval yet


def test_stations_are_named_and_age_out() -> None:
    st = StationTable()
    assert st.heard(255, 190, 6, 8, 1.0)
    assert not st.heard(255, 190, 6, 8, 2.0)
    assert st.heard(1, 194, 18, 8, 2.5)
    active = st.active(4.0, max_age_s=5.0)
    assert [s.describe() for s in active] == ["GCS sysid 255 compid 190", "onboard controller sysid 1 compid 194"]
    assert [s.sysid for s in st.active(7.2, max_age_s=5.0)] == [1]
