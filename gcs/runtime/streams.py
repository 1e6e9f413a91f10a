"""Owning the telemetry rates on a shared link: requested vs seen, and their defence.

ArduSub streams at whatever rate the *last* station asked for. MAVProxy with its default
settings sends REQUEST_DATA_STREAM (every group at 4 Hz) when it connects and every 15 s;
on ArduSub that overrides, for every client of the channel, the per-message intervals we
set with SET_MESSAGE_INTERVAL. A client that re-sends its intervals promptly keeps them.

:class:`StreamGuard` is the pure decision (time is an argument): which of the messages we
asked for arrive too slowly (a gap of :attr:`~StreamGuard.GAP_INTERVALS` requested
intervals, or under :attr:`~StreamGuard.LOW_FRACTION` of the requested rate over
:attr:`~StreamGuard.WINDOW_S`), which to re-request now (at most once per
:attr:`~StreamGuard.RESEND_EVERY_S` per message), and the **one** line per episode for the
operator. :class:`RateDefence` is its edge on a vehicle: it reads the vehicle's
:class:`~gcs.link.rates.RateMeter`, sends SET_MESSAGE_INTERVAL without waiting, and hands
the line to a note callable (the session's: events.log and the TUI). The supervisor's own
rate check (:mod:`gcs.safety`) decides what happens when the defence does not win.

The arrival rate is compared with the request: a 10 Hz Bar30 repeated in a 50 Hz
SCALED_PRESSURE2 still arrives at 50 Hz, and that is what was asked.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING

from gcs.link.codec import mavlink
from gcs.link.rates import StationTable

if TYPE_CHECKING:
    from gcs.vehicle import Vehicle

#: message name -> MAVLink id
_MSG_IDS = {cls.msgname: mid for mid, cls in mavlink.mavlink_map.items()}

__all__ = ["StreamRate", "Observation", "GuardStep", "StreamGuard", "RateDefence", "stream_rates",
           "other_stations"]


@dataclass(frozen=True, slots=True)
class StreamRate:
    """One message the loop asked for: the rate requested and the rate seen (Hz, over 2 s)."""

    name: str
    requested_hz: float
    seen_hz: float


def stream_rates(vehicle: Vehicle, now_s: float) -> dict[str, StreamRate]:
    """Requested vs seen (Hz) for every message the vehicle accepted an interval for."""
    return {name: StreamRate(name, hz, vehicle.rates.rate_hz(name, now_s))
            for name, (hz, _) in sorted(vehicle.requested.items())}


def other_stations(stations: StationTable, now_s: float) -> str:
    """Who else is on the link, for a message to the operator."""
    active = stations.active(now_s, max_age_s=10.0)
    if active:
        return "another station is setting stream rates (" + ", ".join(s.describe() for s in active) + ")"
    # MAVProxy sends its heartbeat to the vehicle only: a router shows no station of its own
    return "another station may be setting stream rates (none heard on this link; MAVProxy does not forward its own)"


@dataclass(frozen=True, slots=True)
class Observation:
    """What the guard knows of one requested message at one instant (clock s, Hz)."""

    name: str
    requested_hz: float
    requested_at_s: float  #: when the vehicle accepted the interval (clock s)
    rate_hz: float  #: arrival rate over :meth:`StreamGuard.window_s`
    gap_s: float  #: vehicle time since its newest sample (s)
    seen_for_s: float  #: vehicle time since its first sample (s): a fresh stream is not judged


@dataclass(frozen=True, slots=True)
class GuardStep:
    resend: tuple[str, ...]  #: messages to re-request now
    note: str | None  #: the one line of a new episode, else None


class StreamGuard:
    """Which requested messages arrive too slowly, what to re-request, and when to say so.

    An *episode* starts when a message goes low and ends once every message has been good
    for :attr:`QUIET_S`; its one note names the messages low at its start, the rate each
    arrives at (the lower of the windowed rate and 1 / the current gap: a rate the gap
    allows at most) and the other stations heard (``others``).
    """

    WINDOW_S = 0.5  #: s, the short window: 50 -> 4 Hz reads low within ~0.2 s...
    WINDOW_SAMPLES = 4.0  #: ...but at least this many requested intervals (a 2 Hz SYS_STATUS: 2 s)
    LOW_FRACTION = 0.5  #: low under this fraction of the requested rate
    GAP_INTERVALS = 4.0  #: ... or after this many requested intervals without a sample
    MIN_GAP_S = 0.06  #: s, the shortest gap judged (loss of one or two samples is no rate change)
    RESEND_EVERY_S = 1.0  #: s, per message
    SETTLE_S = 1.0  #: s after a request before it is judged (the stream ramps up)
    QUIET_S = 3.0  #: s all good that end an episode
    NOTE_AFTER_S = 0.3  #: s into an episode its note is written: the messages low by then, together

    def __init__(self) -> None:
        self._last_resend: dict[str, float] = {}
        self._in_episode = False
        self._good_since: float | None = None
        self._episode_t0 = 0.0
        self._to_note: dict[str, tuple[float, float]] | None = None  #: name -> (lowest seen, asked) Hz
        self.resends = 0  #: SET_MESSAGE_INTERVAL re-sent
        self.episodes = 0  #: episodes noted

    def is_low(self, o: Observation, now_s: float) -> bool:
        if (o.requested_hz <= 0 or now_s - o.requested_at_s < self.SETTLE_S
                or o.seen_for_s < self.window_s(o.requested_hz)):
            return False  # a stream not started yet (a booting vehicle sends only heartbeats) is not slowed
        gap_limit = max(self.GAP_INTERVALS / o.requested_hz, self.MIN_GAP_S)
        return o.gap_s > gap_limit or o.rate_hz < self.LOW_FRACTION * o.requested_hz

    def decide(self, now_s: float, obs: Sequence[Observation], others: str) -> GuardStep:
        low = [o for o in obs if self.is_low(o, now_s)]
        resend = tuple(o.name for o in low if now_s - self._last_resend.get(o.name, -math.inf) >= self.RESEND_EVERY_S)
        for name in resend:
            self._last_resend[name] = now_s
        self.resends += len(resend)
        if low:
            self._good_since = None
            if not self._in_episode:
                self._in_episode, self._episode_t0, self._to_note = True, now_s, {}
                self.episodes += 1
        note = self._collect(now_s, low, others)
        if not low and self._in_episode:
            if self._good_since is None:
                self._good_since = now_s
            elif now_s - self._good_since >= self.QUIET_S:
                self._in_episode = False
        return GuardStep(resend, note)

    def _collect(self, now_s: float, low: Sequence[Observation], others: str) -> str | None:
        """Gather the messages low early in an episode; the note once :attr:`NOTE_AFTER_S` is up."""
        pending = self._to_note
        if pending is None:
            return None
        for o in low:
            seen = self.seen_hz(o)
            pending[o.name] = (min(seen, pending.get(o.name, (seen, 0.0))[0]), o.requested_hz)
        if now_s - self._episode_t0 < self.NOTE_AFTER_S:
            return None
        self._to_note = None
        seen_text = ", ".join(f"{name} at {hz:.0f} Hz (asked {asked:g})"
                              for name, (hz, asked) in sorted(pending.items()))
        return f"stream rates: {seen_text}: {others}; re-sending SET_MESSAGE_INTERVAL"

    @classmethod
    def window_s(cls, requested_hz: float) -> float:
        """The window (s) a message's rate is judged over."""
        return max(cls.WINDOW_S, cls.WINDOW_SAMPLES / requested_hz)

    @staticmethod
    def seen_hz(o: Observation) -> float:
        return min(o.rate_hz, 1.0 / o.gap_s) if o.gap_s > 0 else o.rate_hz


class RateDefence:
    """:class:`StreamGuard` on a vehicle: observe, re-request, note. Call :meth:`tick` often
    (the session does, every :attr:`PERIOD_S`)."""

    PERIOD_S = 0.05  #: s between ticks
    #: the vehicle silent this long (s): a link outage, not a rate change (the supervisor's case)
    SILENT_S = 0.5

    def __init__(self, vehicle: Vehicle, note: Callable[[str], None]) -> None:
        self.vehicle = vehicle
        self.note = note
        self.guard = StreamGuard()

    def observe(self, now_s: float) -> list[Observation]:
        rates = self.vehicle.rates
        return [Observation(name, hz, at, rates.rate_hz(name, now_s, StreamGuard.window_s(hz)),
                            rates.gap_s(name, now_s), rates.seen_for_s(name, now_s))
                for name, (hz, at) in sorted(self.vehicle.requested.items())]

    def tick(self, now_s: float) -> GuardStep | None:
        v = self.vehicle
        if v.link_age() > self.SILENT_S:
            return None
        step = self.guard.decide(now_s, self.observe(now_s), other_stations(v.link.stations, now_s))
        for name in step.resend:
            v.resend_message_interval(_MSG_IDS[name], v.requested[name][0])
        if step.note is not None:
            self.note(step.note)
        return step
