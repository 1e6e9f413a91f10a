"""``mission.legs``: new targets at mission times, each reached at its t_b (issue 22), and
the checks that need the rest of the profile (order, duration, envelope, axes flown)."""

from __future__ import annotations

import math
from typing import Annotated, Self

from pydantic import Field, model_validator
from pydantic.dataclasses import dataclass

from gcs.profile.types import CONFIG, STRICT, NonNeg, Section, expect, fail

__all__ = ["Leg", "legs_in_order", "legs_flyable"]


@dataclass(frozen=True, config=CONFIG)
class Leg(Section):
    """``mission.legs[]`` — at ``at_s`` (mission s) a new ``depth`` (m) and/or ``heading_deg`` (deg), reached
    at t_b from the state measured then (``t_b_s``; default the controller's), as the operator's target."""
    at_s: NonNeg
    depth: Annotated[float | None, STRICT, expect("a number or null")] = None
    heading_deg: Annotated[float | None, STRICT, expect("a number or null")] = None
    t_b_s: Annotated[float | None, STRICT, Field(gt=0), expect("a positive number or null")] = None

    @property
    def heading_rad(self) -> float | None:
        """``heading_deg`` in rad (None: no heading)."""
        return None if self.heading_deg is None else math.radians(self.heading_deg)

    @model_validator(mode="after")
    def _some_target(self) -> Self:
        if self.depth is None and self.heading_deg is None:
            fail("a leg needs a depth and/or a heading_deg")
        for what, v in (("depth", self.depth), ("heading_deg", self.heading_deg), ("at_s", self.at_s)):
            if v is not None and not math.isfinite(v):
                fail(f"{v} is not a finite number", what)
        return self


def legs_in_order(legs: tuple[Leg, ...], duration_s: float) -> None:
    """Each leg after the one before it and before the mission's end (``mission.legs[i].at_s``)."""
    for i, (a, b) in enumerate(zip(legs, legs[1:], strict=False)):
        if not b.at_s > a.at_s:
            fail(f"at_s {b.at_s:g} s is not after the leg before it ({a.at_s:g} s)", "legs", i + 1, "at_s")
    for i, leg in enumerate(legs):
        if leg.at_s >= duration_s:
            fail(f"at {leg.at_s:g} s the mission ({duration_s:g} s) is over", "legs", i, "at_s")


def legs_flyable(legs: tuple[Leg, ...], lo: float, hi: float, env: str, axes: tuple[str, ...]) -> None:
    """Each leg's depth inside the envelope [``lo``, ``hi``] m (``env`` says it) and on an axis flown."""
    for i, leg in enumerate(legs):
        if leg.depth is not None and not lo <= leg.depth <= hi:
            fail(f"depth {leg.depth:g} m is {env}", "mission", "legs", i, "depth")
        for axis, v in (("z", leg.depth), ("yaw", leg.heading_deg)):
            if v is not None and axis not in axes:
                fail(f"{axis} is not in controller.axes: nothing would fly to it", "mission", "legs", i)
