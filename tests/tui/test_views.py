"""Pure pieces of the panels: rates, angle display, bars, the chart's bookkeeping."""

import math

import pytest
from numpy.testing import assert_allclose

from gcs.tui.views import RateMeter, heading_deg, wrap_deg
from gcs.tui.widgets import TraceChart, coefficient_bar, fmt


def test_rate_meter_counts_per_clock_second():
    m = RateMeter(window_s=2.0)
    assert math.isnan(m.update(0.0, 0))
    for k in range(1, 41):  # 37 messages per 0.1 s of clock time
        r = m.update(0.1 * k, 37 * k)
    assert_allclose(r, 370.0, rtol=1e-9)
    # a counter that goes back (new session or mission) starts over instead of going negative
    assert math.isnan(m.update(5.0, 3))
    assert_allclose(m.update(5.5, 8), 10.0)


def test_heading_and_wrap():
    assert_allclose(heading_deg(-math.pi / 2), 270.0)
    assert_allclose(heading_deg(4.0 * math.pi + 0.1), math.degrees(0.1))
    assert_allclose(wrap_deg(350.0), -10.0)
    assert_allclose(wrap_deg(-190.0), 170.0)
    assert math.isnan(heading_deg(math.nan))


@pytest.mark.parametrize("u, left, right", [(0.0, 0, 0), (0.5, 0, 6), (-0.25, 3, 0), (1.0, 0, 12), (-3.0, 12, 0)])
def test_coefficient_bar_grows_from_the_centre(u, left, right):
    bar = coefficient_bar(u, 12)
    assert len(bar) == 25 and bar[12] == "│"
    assert bar[:12].count("█") == left and bar[13:].count("█") == right


def test_fmt_hides_non_numbers():
    assert fmt(math.nan) == "-" and fmt(None) == "-" and fmt(math.inf) == "-" and fmt(1.234, ".1f") == "1.2"


def test_chart_keeps_the_window_and_restarts_with_a_new_mission():
    c = TraceChart("depth", "m", window_s=30.0)
    for k in range(401):
        c.add(0.1 * k, 0.5, 0.4)
    assert c.points[0][0] >= 40.0 - 30.0 - 1e-9 and c.points[-1][0] == pytest.approx(40.0)
    lo, hi = c.y_range()
    assert lo < 0.4 and hi > 0.5
    c.add(0.0, 0.1, 0.1)  # mission time went back: a new mission
    assert len(c.points) == 1
