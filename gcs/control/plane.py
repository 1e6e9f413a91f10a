"""Trajectories in the horizontal plane (x north, y east, NED) and a heading along them.

A :class:`PlanePath` gives x and y together and the heading of its tangent; adapters make
per-axis :class:`~gcs.control.trajectory.Trajectory` objects of it, so the controllers and
:class:`~gcs.control.trajectory.Reference6` use it unchanged (the paper's future work: the
x and y axes with the same controllers). Time is an argument; angles in rad, unwrapped
(continuous), so a heading reference never jumps by 2 pi.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from .angles import wrap_pi
from .trajectory import min_jerk

__all__ = ["Circle", "Lawnmower", "PlaneAxis", "PathHeading"]

Sample = tuple[float, float, float]


@dataclass(frozen=True)
class Circle:
    """Constant-speed circle: x = cx + R cos(theta), y = cy + R sin(theta), theta = theta0 + s w (t - t0).

    Parameters
    ----------
    center_x_m, center_y_m : float
        Centre (m, NED).
    radius_m : float
        Radius (m), > 0.
    period_s : float
        Time for one lap (s), > 0; the speed is 2 pi R / period.
    clockwise : bool
        Seen from above (NED: theta increasing turns from north towards east).
    theta0_rad : float
        Where on the circle the path is at ``t_start`` (0 = north of the centre).
    """

    center_x_m: float
    center_y_m: float
    radius_m: float
    period_s: float
    clockwise: bool = True
    theta0_rad: float = 0.0
    t_start: float = 0.0

    def __post_init__(self) -> None:
        if not (self.radius_m > 0 and self.period_s > 0):
            raise ValueError(f"circle needs radius_m > 0 and period_s > 0, got {self.radius_m}, {self.period_s}")

    @property
    def _w(self) -> float:
        return (1.0 if self.clockwise else -1.0) * 2.0 * math.pi / self.period_s

    def sample_xy(self, t: float) -> tuple[Sample, Sample]:
        w = self._w
        th = self.theta0_rad + w * (t - self.t_start)
        c, s, r = math.cos(th), math.sin(th), self.radius_m
        return ((self.center_x_m + r * c, -r * w * s, -r * w * w * c),
                (self.center_y_m + r * s, r * w * c, -r * w * w * s))

    def heading(self, t: float) -> Sample:
        w = self._w
        th = self.theta0_rad + w * (t - self.t_start)
        return th + math.copysign(math.pi / 2.0, w), w, 0.0


class Lawnmower:
    """Survey pattern: legs along x of ``length_m``, stepping ``spacing_m`` in y between legs.

    The vehicle comes to rest at every corner (minimum-jerk segments at a mean speed of
    ``speed_mps``) and turns there for ``turn_s`` while holding position, so the heading
    along the path is always defined and smooth.

    Parameters
    ----------
    origin_x_m, origin_y_m : float
        Start of the first leg (m, NED).
    length_m, spacing_m : float
        Leg length along +x / -x alternately (m) and the step in +y between legs (m).
    legs : int
        Number of legs along x (>= 1).
    speed_mps : float
        Mean speed along each segment (m/s), > 0.
    turn_s : float
        Time to turn at each corner (s), > 0.
    t_start : float
        When the first leg starts (s); before it the path holds the origin.
    """

    def __init__(self, origin_x_m: float, origin_y_m: float, length_m: float, spacing_m: float, legs: int,
                 speed_mps: float, turn_s: float = 5.0, t_start: float = 0.0) -> None:
        if not (length_m > 0 and spacing_m > 0 and legs >= 1 and speed_mps > 0 and turn_s > 0):
            raise ValueError("lawnmower needs length_m, spacing_m, speed_mps, turn_s > 0 and legs >= 1")
        pts = [(origin_x_m, origin_y_m)]
        x, y = origin_x_m, origin_y_m
        for leg in range(legs):
            x = x + (length_m if leg % 2 == 0 else -length_m)
            pts.append((x, y))
            if leg < legs - 1:
                y = y + spacing_m
                pts.append((x, y))
        # segments: (t0, t1, p0, p1, heading); turns: heading transitions at each corner
        self._segs: list[tuple[float, float, tuple[float, float], tuple[float, float], float]] = []
        t = t_start
        for (x0, y0), (x1, y1) in zip(pts, pts[1:], strict=False):
            d = math.hypot(x1 - x0, y1 - y0)
            hdg = math.atan2(y1 - y0, x1 - x0)
            if self._segs:
                prev = self._segs[-1][4]
                hdg = prev + wrap_pi(hdg - prev)  # shortest turn, unwrapped
                t += turn_s  # turn in place at the corner
            self._segs.append((t, t + d / speed_mps, (x0, y0), (x1, y1), hdg))
            t += d / speed_mps
        self.turn_s = turn_s
        self.t_end = t
        self.points = tuple(pts)

    def _segment(self, t: float) -> int:
        for i, seg in enumerate(self._segs):
            if t < seg[1]:
                return i
        return len(self._segs) - 1

    def sample_xy(self, t: float) -> tuple[Sample, Sample]:
        i = self._segment(t)
        t0, t1, (x0, y0), (x1, y1), _ = self._segs[i]
        T = t1 - t0
        p, dp, ddp = min_jerk((t - t0) / T)  # holds the start before t0 (turning), the end after t1
        dx, dy = x1 - x0, y1 - y0
        return ((x0 + dx * p, dx * dp / T, dx * ddp / (T * T)),
                (y0 + dy * p, dy * dp / T, dy * ddp / (T * T)))

    def heading(self, t: float) -> Sample:
        i = self._segment(t)
        t0, _, _, _, hdg = self._segs[i]
        if i == 0 or t >= t0:
            return hdg, 0.0, 0.0
        prev = self._segs[i - 1][4]
        T = self.turn_s
        p, dp, ddp = min_jerk((t - (t0 - T)) / T)
        d = hdg - prev
        return prev + d * p, d * dp / T, d * ddp / (T * T)


PlanePath = Circle | Lawnmower


@dataclass(frozen=True)
class PlaneAxis:
    """The x (``index`` 0) or y (1) component of a plane path, as a per-axis trajectory."""

    path: PlanePath
    index: int

    def sample(self, t: float) -> Sample:
        return self.path.sample_xy(t)[self.index]


@dataclass(frozen=True)
class PathHeading:
    """Heading along a plane path's tangent, plus a fixed ``offset_rad`` (e.g. pi: backwards)."""

    path: PlanePath
    offset_rad: float = 0.0

    def sample(self, t: float) -> Sample:
        psi, r, rdot = self.path.heading(t)
        return psi + self.offset_rad, r, rdot
