"""The safety supervisor: which axes may be commanded now, and why not.

Pure: it is given ages and values and returns a decision; the control loop applies it.

- Vehicle heartbeat older than ``heartbeat_timeout_s`` (with no other traffic in the last
  0.5 s, see :meth:`gcs.vehicle.Vehicle.link_age`) → everything neutral, **latched**:
  it never resumes by itself; the operator restarts (:meth:`Supervisor.reset`).
- Depth sample older than ``depth_stale_s`` (or frozen: the same value repeated for
  ``depth_frozen_s``) → heave neutral. Attitude stale → roll, pitch and yaw neutral.
- Position (x/y control only) older than ``depth_stale_s`` → surge and sway neutral.
- Depth envelope: a heave demand that pushes further out of ``[min_depth_m, max_depth_m]``
  (judged on the depth predicted for when the demand acts) is cut.
- Link latency (TIMESYNC round trip / 2) above ``max_latency_s`` → every axis neutral.
- Abort → neutral, latched.

The limits are the profile's :class:`gcs.profile.SafetyConfig` (one set of defaults, stated
there).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
import numpy.typing as npt

from gcs.control import PITCH, ROLL, YAW, X, Y, Z
from gcs.profile import SafetyConfig

BoolVec = npt.NDArray[np.bool_]


@dataclass(frozen=True)
class Decision:
    mask: BoolVec  #: (6,) bool, axes that may be commanded
    state: str  #: "ok" or the reasons, comma separated
    latched: bool  #: everything neutral until reset

    @property
    def ok(self) -> bool:
        return self.state == "ok"


@dataclass
class Supervisor:
    limits: SafetyConfig = field(default_factory=SafetyConfig)
    latched_reason: str | None = None
    events: list[tuple[float, str]] = field(default_factory=list)
    _last_state: str = "ok"
    _depth_value: float | None = None
    _depth_since: float = 0.0

    def abort(self, t: float, why: str = "abort") -> None:
        if self.latched_reason is None:
            self.latched_reason = why
            self.events.append((t, why))

    def reset(self) -> None:
        """The operator's restart after a latched stop."""
        self.latched_reason = None

    def check(
        self,
        t: float,
        heartbeat_age_s: float,
        depth_age_s: float,
        attitude_age_s: float,
        depth_m: float | None,
        position_age_s: float | None = None,
        latency_s: float = 0.0,
    ) -> Decision:
        """``position_age_s`` (None when x/y are not flown): stale → x and y neutral.
        ``latency_s``: the link's one-way latency; above ``max_latency_s`` every axis is
        neutral (a loop closed through a slow link limit-cycles), until it comes down."""
        lim = self.limits
        if heartbeat_age_s > lim.heartbeat_timeout_s:
            self.abort(t, f"vehicle heartbeat lost ({heartbeat_age_s:.1f} s)")
        if self.latched_reason is not None:
            return self._decide(t, np.zeros(6, dtype=bool), self.latched_reason, True)
        mask = np.ones(6, dtype=bool)
        reasons: list[str] = []
        if latency_s > lim.max_latency_s:
            mask[:] = False
            reasons.append(f"link latency {latency_s * 1e3:.0f} ms")
        frozen = False
        if depth_m is not None and math.isfinite(depth_m):
            if depth_m != self._depth_value:
                self._depth_value, self._depth_since = depth_m, t
            frozen = t - self._depth_since > lim.depth_frozen_s
        stale = depth_age_s > lim.depth_stale_s or depth_m is None or not math.isfinite(depth_m)
        if stale or frozen:
            mask[Z] = False
            # An old sample also repeats its value: say "stale", the root cause, first.
            reasons.append("depth stale" if stale else "depth frozen")
        if position_age_s is not None and position_age_s > lim.depth_stale_s:
            mask[[X, Y]] = False
            reasons.append("position stale")
        if attitude_age_s > lim.attitude_stale_s:
            mask[[ROLL, PITCH, YAW]] = False
            reasons.append("attitude stale")
        return self._decide(t, mask, ", ".join(reasons) or "ok", False)

    def _decide(self, t: float, mask: BoolVec, state: str, latched: bool) -> Decision:
        if state != self._last_state:
            self.events.append((t, state))
            self._last_state = state
        return Decision(mask, state, latched)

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
