"""Measured message rates and the other stations on a link (pure: time is an argument).

ArduSub streams at whatever rate the *last* station asked for: a MAVProxy or QGC on the same
channel can turn our 50 Hz ATTITUDE into 4 Hz (REQUEST_DATA_STREAM overrides per-message
intervals). So the app measures what arrives instead of trusting what it requested.

:class:`RateMeter` counts each message type over a sliding window of the **vehicle's**
timestamps (time_boot_ms), so bunching on the tether (TCP, a busy laptop) does not look like
a rate change; "now" on the vehicle's clock is extrapolated from the newest stamped message
by the local time since it arrived, so a stream that stops reads as a falling rate even when
every stream stops. :class:`StationTable` remembers the other stations whose heartbeats
share the link (sysid, compid, MAV_TYPE), to name who is changing rates.
"""

from __future__ import annotations

import bisect
import math
from collections import deque
from dataclasses import dataclass

__all__ = ["RateMeter", "Station", "StationTable", "MAV_TYPE_NAMES"]

#: MAV_TYPE values worth a name in a message to the operator (common.xml).
MAV_TYPE_NAMES = {6: "GCS", 12: "submarine", 18: "onboard controller", 26: "gimbal", 27: "ADS-B", 30: "camera"}


class RateMeter:
    """Arrival rate (Hz) per message type over the last ``window_s`` seconds of vehicle time.

    ``observe(name, t_vehicle_s, t_rx_s)`` for every message (``t_vehicle_s`` the vehicle's
    stamp, or None for unstamped messages such as HEARTBEAT: they are counted at the
    extrapolated vehicle time). ``rate_hz(name, now_rx_s)`` is the count inside the window
    divided by the window, or by the time since the first sample while the window is not
    yet full (so a fresh stream is not under-read for its first ``window_s``).
    """

    def __init__(self, window_s: float = 2.0) -> None:
        if not window_s > 0:
            raise ValueError(f"window_s must be positive, got {window_s}")
        self.window_s = window_s
        self._stamps: dict[str, deque[float]] = {}
        self._first: dict[str, float] = {}
        #: types that ever got a stamp older than their newest (reordered): counted by a scan,
        #: the others by bisection (the same count; rate_hz runs every control step)
        self._unsorted: set[str] = set()
        self._anchor: tuple[float, float] | None = None  #: (vehicle s, rx s) of the newest stamped message

    def vehicle_now(self, now_rx_s: float) -> float | None:
        """The vehicle's time (s since boot) at local time ``now_rx_s``; None before any stamp."""
        if self._anchor is None:
            return None
        tv, trx = self._anchor
        return tv + max(0.0, now_rx_s - trx)

    def observe(self, name: str, t_vehicle_s: float | None, t_rx_s: float) -> None:
        if t_vehicle_s is not None:
            if self._anchor is not None and t_vehicle_s + 1.0 < self._anchor[0]:
                self.reset()  # the vehicle's clock went back: a reboot; old stamps mean nothing
            if self._anchor is None or t_vehicle_s >= self._anchor[0]:
                self._anchor = (t_vehicle_s, t_rx_s)
            t = t_vehicle_s
        else:
            vn = self.vehicle_now(t_rx_s)
            t = t_rx_s if vn is None else vn
        q = self._stamps.get(name)
        if q is None:
            q = self._stamps[name] = deque()
            self._first[name] = t
        if q and not t >= q[-1]:
            self._unsorted.add(name)
        q.append(t)
        lo = t - self.window_s
        while q and q[0] <= lo:
            q.popleft()

    def rate_hz(self, name: str, now_rx_s: float, window_s: float | None = None) -> float:
        """Messages per second of ``name`` in the window ending now (0 if never seen).

        ``window_s`` (s, at most :attr:`window_s`): a shorter window, which sees a change
        sooner and noisier (the stream guard's); None: the meter's own window.
        """
        q = self._stamps.get(name)
        if not q:
            return 0.0
        w = self.window_s if window_s is None else min(window_s, self.window_s)
        now = self.vehicle_now(now_rx_s)
        if now is None:
            now = q[-1]
        lo = now - w
        n = sum(1 for s in q if s > lo) if name in self._unsorted else len(q) - bisect.bisect_right(q, lo)
        span = min(w, max(now - self._first[name], 1e-9))
        # A stream seen for less than a window: its rate over the time it has been seen,
        # counting from the first sample (n - 1 intervals), once there are two samples.
        if span < w:
            return (n - 1) / span if n >= 2 else 0.0
        return n / w

    def seen_for_s(self, name: str, now_rx_s: float) -> float:
        """Vehicle time (s) since the first ``name`` (0 if never seen)."""
        now = self.vehicle_now(now_rx_s)
        return 0.0 if now is None or name not in self._first else max(0.0, now - self._first[name])

    def gap_s(self, name: str, now_rx_s: float) -> float:
        """Vehicle time (s) since the newest ``name``; inf if never seen."""
        q = self._stamps.get(name)
        now = self.vehicle_now(now_rx_s)
        if not q or now is None:
            return math.inf
        return max(0.0, now - q[-1])

    def rates(self, now_rx_s: float) -> dict[str, float]:
        """Every message type seen, with its rate (Hz) now."""
        return {name: self.rate_hz(name, now_rx_s) for name in sorted(self._stamps)}

    def seen(self, name: str) -> bool:
        return bool(self._stamps.get(name))

    def reset(self) -> None:
        self._stamps.clear()
        self._first.clear()
        self._unsorted.clear()
        self._anchor = None


@dataclass(frozen=True)
class Station:
    """Another station heard on the link: its heartbeat's identity and when it was last heard."""

    sysid: int
    compid: int
    mav_type: int
    autopilot: int
    first_rx_s: float
    last_rx_s: float

    @property
    def kind(self) -> str:
        return MAV_TYPE_NAMES.get(self.mav_type, f"MAV_TYPE {self.mav_type}")

    def describe(self) -> str:
        """E.g. ``GCS sysid 255 compid 190``, for a message to the operator."""
        return f"{self.kind} sysid {self.sysid} compid {self.compid}"


class StationTable:
    """The stations other than the vehicle heard on a link, by (sysid, compid)."""

    def __init__(self) -> None:
        self._by_id: dict[tuple[int, int], Station] = {}

    def heard(self, sysid: int, compid: int, mav_type: int, autopilot: int, t_rx_s: float) -> bool:
        """Record a heartbeat; True when this station is new."""
        key = (sysid, compid)
        old = self._by_id.get(key)
        first = t_rx_s if old is None else old.first_rx_s
        self._by_id[key] = Station(sysid, compid, mav_type, autopilot, first, t_rx_s)
        return old is None

    def active(self, now_rx_s: float, max_age_s: float = 5.0) -> list[Station]:
        """Stations heard within ``max_age_s`` (s) of ``now_rx_s``, oldest first."""
        return sorted((s for s in self._by_id.values() if now_rx_s - s.last_rx_s <= max_age_s),
                      key=lambda s: (s.first_rx_s, s.sysid, s.compid))

    def all(self) -> list[Station]:
        return sorted(self._by_id.values(), key=lambda s: (s.first_rx_s, s.sysid, s.compid))
