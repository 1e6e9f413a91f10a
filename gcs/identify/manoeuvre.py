"""The identification manoeuvre: a hold whose depth and heading step through targets of
several sizes, each reached at its own t_b (``mission.legs``), so that one short dive moves
heave and yaw at several speeds, both ways, accelerating and braking.

Pure: the anchor (where the vehicle is), the envelope and the limits in; the legs out. The
excitation is the controller's own moves (issue 22's legs: reached at t_b, feasibility-checked
by the mission, the supervisor's envelope and the pre-dive check as for any mission), so the
manoeuvre never commands what a mission would not; a leg the mission finds infeasible is
not flown and says so (events.log).

Why steps at several t_b and not a multisine on the force: the fit (:mod:`gcs.identify.fit`)
needs a range of rates (the quadratic drag), accelerations (the inertia) and holds (the net
buoyancy) — a step reached in 1.5 s gives the first two, the hold between steps the third —
and a closed-loop move stays in the envelope by construction whatever the vehicle's mass is.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

__all__ = ["Manoeuvre", "manoeuvre_legs", "DEPTH_STEPS_M", "HEADING_STEPS_DEG", "T_B_S", "SURFACE_CLEARANCE_M"]

#: depth offsets from the base depth (m, positive down), in order: both signs, several sizes
DEPTH_STEPS_M = (0.25, -0.10, 0.30, 0.0, 0.15, -0.15, 0.28, 0.05, -0.12, 0.20, 0.0, 0.12,
                 0.25, -0.12, 0.10)
#: heading offsets from the start heading (deg), in order
HEADING_STEPS_DEG = (60.0, -30.0, 90.0, 0.0, -60.0, 30.0, 120.0, 20.0, -45.0, 45.0, 0.0, -90.0,
                     -50.0, 0.0, -25.0)
#: the shallowest target (m): the frame is ~0.25 m tall, and a vehicle breaking the surface
#: loses buoyancy as it emerges, a force no heave model here has
SURFACE_CLEARANCE_M = 0.35
#: the t_b of the first leg, to the base depth (s; longer for a longer way)
BASE_T_B_S = 4.0
#: the t_b of each step (s): fast moves for the inertia and the quadratic drag, the last three
#: slow (peak ~0.05 m/s, ~7 deg/s) for the linear drag, which carries the force only there
#: (measured without them, hidden plants: the yaw's linear drag 27-58 % low and the held-out
#: heading's R² 0.74-0.98 on the paper's slow sinusoids)
T_B_S = (1.5, 3.0, 2.0, 4.0, 1.5, 2.5, 2.0, 3.5, 1.5, 2.0, 3.0, 2.5, 12.0, 12.0, 8.0)


@dataclass(frozen=True)
class Manoeuvre:
    """The legs (``mission.legs`` entries as mappings) and the mission's duration (s)."""

    legs: tuple[dict[str, float], ...]
    duration_s: float
    base_depth_m: float


def manoeuvre_legs(start_depth_m: float, start_heading_deg: float, min_depth_m: float, max_depth_m: float,
                   *, settle_s: float = 4.0, hold_s: float = 4.0, scale: float = 1.0,
                   steps: int | None = None) -> Manoeuvre:
    """The manoeuvre from the measured start (m, deg) inside the envelope [min, max] (m).

    The base depth is the start depth moved inside the envelope by the largest step, so
    every target is inside it; ``scale`` (0, 1] shrinks every step (a small pool); ``steps``
    flies only the first that many (default all: a check, not an identification). Each leg
    is flown ``hold_s`` after its t_b (the hold that shows the net buoyancy and the damping
    at rest); the first waits ``settle_s`` after the start.
    """
    if not (0.0 < scale <= 1.0):
        raise ValueError(f"scale must be in (0, 1], got {scale}")
    up = -min(DEPTH_STEPS_M) * scale
    down = max(DEPTH_STEPS_M) * scale
    margin = 0.05  # m inside each bound: the supervisor's own margin is the envelope
    lo = max(min_depth_m + margin, SURFACE_CLEARANCE_M) + up
    hi = max_depth_m - margin - down
    if lo > hi:
        raise ValueError(f"the envelope [{min_depth_m:g}, {max_depth_m:g}] m is under the manoeuvre's "
                         f"{up + down + 2 * margin:.2f} m: give a smaller scale")
    base = min(max(start_depth_m, lo), hi)
    # first down (or up) to the base, slowly: the steps below are sized from there
    to_base = max(BASE_T_B_S, 10.0 * abs(base - start_depth_m))  # ~0.1 m/s at most
    legs: list[dict[str, float]] = [{"at_s": settle_s, "depth": round(base, 4), "t_b_s": round(to_base, 3)}]
    t = settle_s + to_base + hold_s
    n = len(T_B_S) if steps is None else max(1, min(steps, len(T_B_S)))
    for dz, dh, tb in list(zip(DEPTH_STEPS_M, HEADING_STEPS_DEG, T_B_S, strict=True))[:n]:
        legs.append({"at_s": round(t, 3), "depth": round(base + dz * scale, 4),
                     "heading_deg": round((start_heading_deg + dh * scale) % 360.0, 3), "t_b_s": tb})
        t += tb + hold_s
    if not math.isfinite(t):
        raise ValueError("the manoeuvre has no end")
    return Manoeuvre(tuple(legs), round(t, 3), base)
