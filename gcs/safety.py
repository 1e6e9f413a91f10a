"""The safety supervisor: which axes may be commanded now, and why not.

Pure: it is given ages and values and returns a decision; the control loop applies it.

- Vehicle heartbeat older than ``heartbeat_timeout_s`` (with no other traffic in the last
  0.5 s, see :meth:`gcs.vehicle.Vehicle.link_age`) → everything neutral, **latched**:
  it never resumes by itself; the operator restarts (:meth:`Supervisor.reset`).
- Depth sample older than ``depth_stale_s`` (or frozen: the same value repeated for
  ``depth_frozen_s``; or the depth monitor's fault, a sensor turned noisy or jumped:
  :mod:`gcs.control.depth_health`) → heave neutral. Attitude stale → roll, pitch and yaw
  neutral.
- Position (x/y control only) older than ``depth_stale_s`` → surge and sway neutral.
- Depth envelope: a heave demand that pushes further out of ``[min_depth_m, max_depth_m]``
  (judged on the depth predicted for when the demand acts) is cut.
- Link latency (TIMESYNC round trip / 2) above ``max_latency_s`` → every axis neutral.
- Abort → neutral, latched.
- Hysteresis (no flapping): a stale source (depth, attitude, position) is judged stale after
  ``stale_enter_periods`` checks in a row past its limit, and fresh again after
  ``stale_leave_periods`` fresh checks in a row and twice its limit since the last stale
  one, so samples further apart than the limit never read fresh between two of them.
- Stream rate (another station may slow our streams, see :mod:`gcs.runtime.streams`): the
  attitude or depth message arriving below ``min_attitude_rate_hz`` / ``min_depth_rate_hz``
  (entered with the same counts, left with them at 1.25 times the minimum) holds its axes
  neutral ("ATTITUDE below 25 Hz", which stands for that source's staleness too); not
  restored within ``rate_restore_s`` → everything neutral, **latched**, with one reason
  naming the rate and its likely cause.

The limits are the profile's :class:`gcs.profile.SafetyConfig` (one set of defaults, stated
there).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import ClassVar

import numpy as np
import numpy.typing as npt

from gcs.control import PITCH, ROLL, YAW, X, Y, Z
from gcs.profile import SafetyConfig

BoolVec = npt.NDArray[np.bool_]


@dataclass(frozen=True)
class Decision:
    mask: BoolVec  #: (6,) bool, axes that may be commanded (read-only)
    state: str  #: "ok" or the reasons, comma separated
    latched: bool  #: everything neutral until reset

    @property
    def ok(self) -> bool:
        return self.state == "ok"


@dataclass
class Hysteresis:
    """A bad/good state: bad after ``enter`` bad checks in a row, good again after ``leave``
    good checks in a row and ``hold_s`` (s) since the last bad one. ``since`` (s): when it
    last changed."""

    enter: int
    leave: int
    bad: bool = False
    since: float = 0.0
    _run: int = 0
    _last_bad: float = -math.inf

    def update(self, t: float, bad_now: bool, hold_s: float = 0.0) -> bool:
        if bad_now:
            self._last_bad = t
        if bad_now == self.bad:
            self._run = 0
            return self.bad
        self._run += 1
        done = self._run >= self.enter if bad_now else self._run >= self.leave and t - self._last_bad >= hold_s
        if done:
            self.bad, self.since, self._run = bad_now, t, 0
        return self.bad


@dataclass(frozen=True, slots=True)
class RateReading:
    """The arrival rate (Hz) of the message a source comes in, for the rate check."""

    source: str  #: "attitude" or "depth"
    message: str  #: e.g. "ATTITUDE", "SCALED_PRESSURE2"
    rate_hz: float
    cause: str = ""  #: why it may be low (the other stations heard), for the latched reason


@dataclass
class Supervisor:
    limits: SafetyConfig = field(default_factory=SafetyConfig)
    latched_reason: str | None = None
    #: the latch ends the mission (a rate not restored: nothing the operator can reset in flight
    #: brings it back); a heartbeat-loss latch keeps the mission neutral until a restart
    ends_mission: bool = False
    latched_at_s: float | None = None  #: clock s of the latch
    events: list[tuple[float, str]] = field(default_factory=list)
    _last_state: str = "ok"
    _depth_value: float | None = None
    _depth_since: float = 0.0
    _hyst: dict[str, Hysteresis] = field(default_factory=dict)
    _decision: Decision | None = field(default=None, init=False, repr=False, compare=False)  #: the last one given
    #: a stale source is fresh again only after this many of its limits without a stale check:
    #: samples (or bursts of them) further apart than that never read fresh between two
    HOLD_LIMITS: ClassVar[float] = 2.0
    #: a slow source is restored only at this multiple of its minimum rate
    RATE_BAND: ClassVar[float] = 1.25

    def _state(self, key: str) -> Hysteresis:
        h = self._hyst.get(key)
        if h is None:
            h = self._hyst[key] = Hysteresis(self.limits.stale_enter_periods, self.limits.stale_leave_periods)
        return h

    def abort(self, t: float, why: str = "abort", ends_mission: bool = False) -> None:
        if self.latched_reason is None:
            self.latched_reason = self._last_state = why
            self.ends_mission = ends_mission
            self.latched_at_s = t
            self.events.append((t, why))

    def reset(self) -> None:
        """The operator's restart after a latched stop."""
        self.latched_reason = None
        self.ends_mission = False
        self.latched_at_s = None

    def check(
        self,
        t: float,
        heartbeat_age_s: float,
        depth_age_s: float,
        attitude_age_s: float,
        depth_m: float | None,
        position_age_s: float | None = None,
        latency_s: float = 0.0,
        rates: Sequence[RateReading] = (),
        depth_fault: str | None = None,
    ) -> Decision:
        """``position_age_s`` (None when x/y are not flown): stale → x and y neutral.
        ``latency_s``: the link's one-way latency; above ``max_latency_s`` every axis is
        neutral (a loop closed through a slow link limit-cycles), until it comes down.
        ``rates``: the sources whose stream rate is judged (with why each may be low, for
        the latched reason). ``depth_fault``: the depth monitor's reason
        (:mod:`gcs.control.depth_health`), heave neutral while there is one."""
        lim = self.limits
        if heartbeat_age_s > lim.heartbeat_timeout_s:
            self.abort(t, f"vehicle heartbeat lost ({heartbeat_age_s:.1f} s)")
        slow = self._slow(t, rates)  # judged while latched too: an operator's restart sees rates as they are
        if self.latched_reason is not None:
            return self._decide(t, [False] * 6, self.latched_reason, True)
        mask = [True] * 6  # plain bools, one array at the end: cheaper than numpy's indexing at n = 6
        reasons: list[str] = []
        if latency_s > lim.max_latency_s:
            mask = [False] * 6
            reasons.append(f"link latency {latency_s * 1e3:.0f} ms")
        frozen = False
        if depth_m is not None and math.isfinite(depth_m):
            if depth_m != self._depth_value:
                self._depth_value, self._depth_since = depth_m, t
            frozen = t - self._depth_since > lim.depth_frozen_s
        bad_depth = depth_age_s > lim.depth_stale_s or depth_m is None or not math.isfinite(depth_m)
        stale = self._state("depth").update(t, bad_depth, self.HOLD_LIMITS * lim.depth_stale_s)
        if stale or frozen or depth_fault or "depth" in slow:
            mask[Z] = False
            # An old sample also repeats its value: say "stale", the root cause, first; a
            # slow stream whose samples are still fresh enough is named by its rate. One
            # reason: a stale or frozen sensor also upsets its innovations.
            reasons.append("depth stale" if stale else "depth frozen" if frozen else depth_fault if depth_fault
                           else slow["depth"])
        if position_age_s is not None and self._state("position").update(
                t, position_age_s > lim.depth_stale_s, self.HOLD_LIMITS * lim.depth_stale_s):
            mask[X] = mask[Y] = False
            reasons.append("position stale")
        stale = self._state("attitude").update(t, attitude_age_s > lim.attitude_stale_s,
                                               self.HOLD_LIMITS * lim.attitude_stale_s)
        if "attitude" in slow or stale:
            mask[ROLL] = mask[PITCH] = mask[YAW] = False
            reasons.append("attitude stale" if stale else slow["attitude"])
        return self._decide(t, mask, ", ".join(reasons) or "ok", False)

    def _slow(self, t: float, rates: Sequence[RateReading]) -> dict[str, str]:
        """The sources below their minimum rate now (source -> reason); latches the first one
        not restored within ``rate_restore_s``."""
        lim = self.limits
        out: dict[str, str] = {}
        for r in rates:
            floor = lim.min_attitude_rate_hz if r.source == "attitude" else lim.min_depth_rate_hz
            h = self._state("rate:" + r.source)
            # a band as well as counts: a rate hovering at the floor does not flap
            if not h.update(t, floor > 0 and r.rate_hz < floor * (self.RATE_BAND if h.bad else 1.0)):
                continue
            out[r.source] = f"{r.message} below {floor:g} Hz"
            if t - h.since >= lim.rate_restore_s - 1e-9:  # (times are sums of periods: rounding)
                self.abort(t, f"{r.message} at {r.rate_hz:.0f} Hz for {t - h.since:.0f} s, below {floor:g} Hz"
                              + (f": {r.cause}" if r.cause else ""), ends_mission=True)
        return out

    def _decide(self, t: float, mask: list[bool], state: str, latched: bool) -> Decision:
        if state != self._last_state:
            self.events.append((t, state))
            self._last_state = state
        # A state that holds gives the same Decision again (immutable, its mask read-only): no
        # array and no object per check, most of a check's cost at n = 6.
        d = self._decision
        if d is None or d.state != state or d.latched != latched or d.mask.tolist() != mask:
            allowed = np.array(mask, dtype=bool)
            allowed.flags.writeable = False
            d = self._decision = Decision(allowed, state, latched)
        return d

    def limit_heave(self, depth_m: float | None, tau_z: float, rate_mps: float = 0.0, lead_s: float = 0.0) -> float:
        """Cut a heave force (N, +down) that would push further out of the envelope.

        The depth judged is where the vehicle will be by the time the demand acts:
        ``depth_m + rate_mps * lead_s`` (``lead_s`` = sample age + link latency + a period).
        """
        if depth_m is None:
            return 0.0
        if math.isfinite(rate_mps) and lead_s > 0:
            depth_m = depth_m + rate_mps * lead_s
        if depth_m >= self.limits.max_depth_m and tau_z > 0:
            return 0.0
        if depth_m <= self.limits.min_depth_m and tau_z < 0:
            return 0.0
        return tau_z
