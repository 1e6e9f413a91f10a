import math

import numpy as np

from gcs.profile import SafetyConfig
from gcs.safety import Supervisor


def test_heartbeat_loss_latches_until_reset():
    sup = Supervisor(SafetyConfig(heartbeat_timeout_s=2.0, depth_frozen_s=math.inf))
    assert sup.check(0.0, 0.1, 0.1, 0.1, 0.5).ok
    d = sup.check(1.0, 2.5, 0.1, 0.1, 0.5)
    assert d.latched and not d.mask.any() and "heartbeat" in d.state
    # fresh heartbeat again: still latched, no auto-resume
    d = sup.check(2.0, 0.1, 0.1, 0.1, 0.5)
    assert d.latched and not d.mask.any()
    sup.reset()
    assert sup.check(3.0, 0.1, 0.1, 0.1, 0.5).mask.all()


def test_stale_depth_neutralises_heave_only():
    sup = Supervisor(SafetyConfig(depth_stale_s=0.5, depth_frozen_s=math.inf, stale_enter_periods=1,
                                  stale_leave_periods=1))  # no hysteresis: one check each
    d = sup.check(0.0, 0.1, 0.6, 0.1, 0.5)
    assert not d.mask[2] and d.mask[5] and d.mask[3] and "depth stale" in d.state
    d = sup.check(1.0, 0.1, 0.1, 0.7, 0.5)
    assert d.mask[2] and not d.mask[3] and not d.mask[5] and "attitude" in d.state
    assert not sup.check(2.0, 0.1, 0.1, 0.1, math.nan).mask[2]


def test_frozen_depth_detected():
    sup = Supervisor(SafetyConfig(depth_frozen_s=1.0))
    for k in range(11):
        d = sup.check(0.1 * k, 0.1, 0.05, 0.05, 0.4)
    assert d.mask[2]
    d = sup.check(1.2, 0.1, 0.05, 0.05, 0.4)
    assert not d.mask[2] and "frozen" in d.state
    assert sup.check(1.3, 0.1, 0.05, 0.05, 0.401).mask[2]


def test_envelope_cuts_only_outward_heave():
    sup = Supervisor(SafetyConfig(min_depth_m=0.0, max_depth_m=0.95))
    assert sup.limit_heave(0.96, +10.0) == 0.0  # deeper: cut
    assert sup.limit_heave(0.96, -10.0) == -10.0  # back up: allowed
    assert sup.limit_heave(-0.01, -5.0) == 0.0
    assert sup.limit_heave(0.5, 7.0) == 7.0
    assert np.isfinite(sup.limit_heave(0.5, 7.0))


def test_a_state_that_holds_gives_the_same_decision_and_a_change_a_new_one():
    # the loop's path: no new array or object while nothing changes; the mask cannot be
    # modified through the shared decision
    sup = Supervisor(SafetyConfig(depth_stale_s=0.5, depth_frozen_s=math.inf, stale_enter_periods=1))
    a = sup.check(0.0, 0.1, 0.1, 0.1, 0.5)
    assert sup.check(0.1, 0.1, 0.1, 0.1, 0.5) is a and not a.mask.flags.writeable
    b = sup.check(0.2, 0.1, 0.9, 0.1, 0.5)  # depth stale: heave masked
    assert b is not a and not b.mask[2] and b.mask[5] and a.mask.all() and a.ok
