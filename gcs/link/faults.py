"""Link fault injection: a transport wrapper that loses, delays, duplicates, reorders and
corrupts MAVLink frames, and silences the link for a while, reproducibly.

Used by the reliability tests and by ``gcs dry-run --faults SPEC`` / ``gcs run --faults SPEC``.

The spec (``loss=0.3,latency_ms=200,...``) is described and parsed in
:mod:`gcs.link.faultspec`.

Faults act per MAVLink frame, like a lossy UDP link: the byte stream is split into frames
with the project's codec, and each frame is lost / delayed / duplicated / corrupted as a
whole. Bytes that are not frames (noise, frames with a bad CRC, unknown message ids) are
passed through unchanged (delayed like frames), so garbage still reaches the receiver's
codec. The random stream is seeded per direction (``random.Random``), so a run with the same
spec, seed and traffic is the same run.

Delayed frames are released when the clock passes their due time: inside ``deliver()``
when the inner transport has one (the in-process simulator calls it after every 5 ms of
simulated time), otherwise by a small asyncio task that wakes every 5 ms.
"""

from __future__ import annotations

import asyncio
import contextlib
import heapq
import math
import random
from collections.abc import Callable
from dataclasses import dataclass, fields
from typing import Any

from gcs.clock import Clock
from gcs.link.codec import Codec, mavlink
from gcs.link.faultspec import DIRECTIONS, DirectionFaults, FaultSpec, parse_spec, with_direction
from gcs.link.transport import OnData, Transport

__all__ = ["DIRECTIONS", "DirectionFaults", "FaultSpec", "FaultCounters", "FaultyTransport", "parse_spec", "wrap",
           "with_direction"]

#: A reordered frame waits at most this long (s) for a following frame to overtake it.
REORDER_HOLD_S = 0.1
#: Release period (s) of the asyncio pump on network transports.
PUMP_PERIOD_S = 0.005


@dataclass
class FaultCounters:
    """What the injector did in one direction (frames unless named bytes)."""

    frames: int = 0  #: frames that entered
    passed: int = 0  #: frames delivered (a duplicate counts once more in ``duplicated``)
    dropped: int = 0  #: frames not delivered: random loss plus drop windows
    silenced: int = 0  #: of ``dropped``, those lost to a drop window
    delayed: int = 0  #: frames given a non-zero delay
    duplicated: int = 0  #: extra copies delivered
    reordered: int = 0  #: frames held back behind the next one
    corrupted: int = 0  #: frames delivered with one bit flipped
    garbage_bytes: int = 0  #: non-frame bytes passed through
    garbage_silenced_bytes: int = 0  #: non-frame bytes swallowed by a drop window

    def as_dict(self) -> dict[str, int]:
        return {f.name: getattr(self, f.name) for f in fields(self)}


class _Direction:
    """Splitting, fault decisions and the delay queue of one direction."""

    def __init__(self, name: str, faults: DirectionFaults, rng: random.Random, owner: FaultyTransport) -> None:
        self.name = name
        self.f = faults
        self.rng = rng
        self.owner = owner
        self.splitter = Codec(0, 0).mav  # the codec's parser: frames out, garbage as bad data
        self.counters = FaultCounters()
        self.sink: Callable[[bytes], None] | None = None
        self._queue: list[tuple[float, int, bytes, bool]] = []  # (due, seq, data, is_frame)
        self._seq = 0
        self._last_due = -math.inf
        self._held: tuple[bytes, float] | None = None  # reordered frame, time it was held

    # -- input ------------------------------------------------------------------------------
    def _split(self, data: bytes) -> list[tuple[bytes, bool]]:
        try:
            msgs = self.splitter.parse_buffer(data) or []
        except Exception:  # pathological input: pass the bytes on raw, as the codec would see them
            self.splitter.buf = bytearray()
            self.splitter.buf_index = 0
            return [(bytes(data), False)]
        out = []
        for m in msgs:
            raw = bytes(m.get_msgbuf())
            is_frame = not isinstance(m, (mavlink.MAVLink_bad_data, mavlink.MAVLink_unknown))
            out.append((raw, is_frame))
        return out

    def push(self, data: bytes, now: float) -> None:
        t_rel = self.owner._rel(now)
        for raw, is_frame in self._split(data):
            if is_frame:
                self._frame(raw, now, t_rel)
            elif self.f.silent(t_rel):
                self.counters.garbage_silenced_bytes += len(raw)
            else:
                self.counters.garbage_bytes += len(raw)
                self._schedule(raw, now, self._delay(), False)
        self.release(now)

    def _delay(self) -> float:
        f = self.f
        if f.jitter_s > 0:
            return max(0.0, f.latency_s + self.rng.uniform(-f.jitter_s, f.jitter_s))
        return f.latency_s

    def _frame(self, raw: bytes, now: float, t_rel: float) -> None:
        f, c, rng = self.f, self.counters, self.rng
        c.frames += 1
        if f.silent(t_rel):
            c.dropped += 1
            c.silenced += 1
            return
        if f.loss and rng.random() < f.loss:
            c.dropped += 1
            return
        if f.corrupt and rng.random() < f.corrupt:
            buf = bytearray(raw)
            i = rng.randrange(len(buf))
            buf[i] ^= 1 << rng.randrange(8)
            raw = bytes(buf)
            c.corrupted += 1
        copies = 2 if f.duplicate and rng.random() < f.duplicate else 1
        if copies == 2:
            c.duplicated += 1
        delay = self._delay()
        if delay > 0:
            c.delayed += 1
        if f.reorder and self._held is None and rng.random() < f.reorder:
            c.reordered += 1
            self._held = (raw * copies, now + delay)
            return
        self._schedule(raw * copies, now, delay, True)
        if self._held is not None:  # the held frame goes right behind this one
            held, _ = self._held
            self._held = None
            self._schedule(held, now, delay, True)

    def _schedule(self, data: bytes, now: float, delay: float, is_frame: bool) -> None:
        # FIFO: jitter varies the delay but never lets a later frame overtake an earlier one.
        due = max(now + delay, self._last_due)
        self._last_due = due
        self._seq += 1
        heapq.heappush(self._queue, (due, self._seq, data, is_frame))

    # -- output -----------------------------------------------------------------------------
    def release(self, now: float) -> None:
        if self._held is not None and now - self._held[1] >= REORDER_HOLD_S:
            held, _ = self._held
            self._held = None
            self._schedule(held, now, 0.0, True)
        q = self._queue
        out = []
        while q and q[0][0] <= now + 1e-12:
            due, _, data, is_frame = heapq.heappop(q)
            if self.f.silent(self.owner._rel(due)):
                # due inside a drop window: the link is silent then, whatever was in flight
                if is_frame:
                    self.counters.dropped += 1
                    self.counters.silenced += 1
                else:
                    self.counters.garbage_silenced_bytes += len(data)
                continue
            if is_frame:
                self.counters.passed += 1
            out.append(data)
        if out and self.sink is not None:
            self.sink(b"".join(out))

    @property
    def pending(self) -> int:
        return len(self._queue) + (self._held is not None)


class FaultyTransport(Transport):
    """A :class:`~gcs.link.transport.Transport` that injects faults around another one.

    Parameters
    ----------
    inner : Transport
        The real transport (network, serial, or ``gcs.dryrun.SimTransport``).
    spec : FaultSpec
    clock : Clock
        ``clock.now()`` (s) stamps frames and decides when delayed ones are due.
    seed : int
        Seeds the random streams (one per direction).

    Attributes
    ----------
    rx, tx : FaultCounters
        What was done to each direction.
    t0 : float or None
        Clock time of the first byte through the wrapper (the ``drop`` time base).
    """

    def __init__(self, inner: Transport, spec: FaultSpec, clock: Clock, seed: int = 0) -> None:
        # no super().__init__(): connected / on_reconnect / ... live on the inner transport
        self.inner = inner
        self.spec = spec
        self.clock = clock
        self.seed = seed
        self.t0: float | None = None
        self._dirs = {
            d: _Direction(d, getattr(spec, d), random.Random(f"gcs.link.faults:{seed}:{d}"), self) for d in DIRECTIONS
        }
        self._dirs["tx"].sink = inner.write
        self._on_data: OnData | None = None
        self._pump: asyncio.Task | None = None
        self.description = f"{inner.description} with faults ({spec.text})"

    # -- the inner transport's state --------------------------------------------------------
    def __getattr__(self, name: str) -> Any:  # link_id, vehicle, reconnects, ... of the inner transport
        if name == "inner":  # not yet set (during unpickling or a failed __init__)
            raise AttributeError(name)
        return getattr(self.inner, name)

    connected = property(lambda self: self.inner.connected, lambda self, v: setattr(self.inner, "connected", v))
    on_reconnect = property(lambda self: self.inner.on_reconnect,
                            lambda self, v: setattr(self.inner, "on_reconnect", v))
    on_disconnect = property(lambda self: self.inner.on_disconnect,
                             lambda self, v: setattr(self.inner, "on_disconnect", v))

    @property
    def rx(self) -> FaultCounters:
        return self._dirs["rx"].counters

    @property
    def tx(self) -> FaultCounters:
        return self._dirs["tx"].counters

    def counters(self) -> dict[str, dict[str, int]]:
        """Both directions' counters as plain dicts (for printing and metrics)."""
        return {d: self._dirs[d].counters.as_dict() for d in DIRECTIONS}

    def _rel(self, t: float) -> float:
        return t - (self.t0 if self.t0 is not None else t)

    def _stamp(self) -> float:
        now = self.clock.now()
        if self.t0 is None:
            self.t0 = now
        return now

    # -- Transport --------------------------------------------------------------------------
    async def open(self, on_data: OnData) -> None:
        self._on_data = on_data
        self._dirs["rx"].sink = on_data
        await self.inner.open(self._from_inner)
        if not self.inner.clock_driven:  # nobody calls deliver(): release on our own schedule
            self._pump = asyncio.get_running_loop().create_task(self._pump_loop(), name="fault-injector")

    def _from_inner(self, data: bytes) -> None:
        self._dirs["rx"].push(data, self._stamp())

    def write(self, data: bytes) -> None:
        self._dirs["tx"].push(data, self._stamp())

    def release(self) -> None:
        """Deliver what is due now in both directions."""
        now = self.clock.now()
        for d in self._dirs.values():
            d.release(now)

    def deliver(self) -> None:
        """The simulator's hook: pull the vehicle's output through the faults, release what is due."""
        self.inner.deliver()
        self.release()

    async def _pump_loop(self) -> None:
        while True:
            await asyncio.sleep(PUMP_PERIOD_S)
            self.release()

    async def close(self) -> None:
        if self._pump is not None:
            self._pump.cancel()
            with contextlib.suppress(asyncio.CancelledError, Exception):
                await self._pump
            self._pump = None
        await self.inner.close()

    @property
    def pending(self) -> int:
        """Frames (and garbage chunks) still in flight in either direction."""
        return sum(d.pending for d in self._dirs.values())


def wrap(transport: Transport, spec: str | FaultSpec, clock: Clock, seed: int = 0) -> FaultyTransport:
    """Wrap ``transport`` with the faults of ``spec`` (a string is parsed with :func:`parse_spec`)."""
    if isinstance(spec, str):
        spec = parse_spec(spec)
    return FaultyTransport(transport, spec, clock, seed=seed)
