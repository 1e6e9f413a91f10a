"""RateMeter counts a window by bisection while a stream's stamps are in order, by a scan once
one came out of order: both give the rate a scan of every stream gives."""

import random

from gcs.link.rates import RateMeter


def test_bisection_and_scan_give_the_same_rates_in_order_and_reordered():
    rng = random.Random(7)
    meter, scanned = RateMeter(window_s=1.0), RateMeter(window_s=1.0)
    scanned._unsorted.update({"ATTITUDE", "SCALED_PRESSURE2"})  # the reference: always the scan
    t = 0.0
    for k in range(400):
        t += rng.uniform(0.01, 0.03)
        late = 0.05 if k > 200 and k % 17 == 0 else 0.0  # some stamps out of order after k = 200
        for m in (meter, scanned):
            m.observe("ATTITUDE", t, t)
            m.observe("SCALED_PRESSURE2", round(t, 1) - late, t)  # repeats, then reordered
        now = t + rng.uniform(0.0, 0.05)
        for name in ("ATTITUDE", "SCALED_PRESSURE2"):
            for w in (None, 0.5):
                assert meter.rate_hz(name, now, w) == scanned.rate_hz(name, now, w)
    assert meter._unsorted == {"SCALED_PRESSURE2"}
