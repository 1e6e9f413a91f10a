"""Link fault injection: a transport wrapper that loses, delays, duplicates, reorders and
corrupts MAVLink frames, and silences the link for a while, reproducibly.

Used by the reliability tests and by ``gcs dry-run --faults SPEC`` / ``gcs run --faults SPEC``.

Spec
----
Comma-separated ``key=value`` items, e.g.
``loss=0.3,latency_ms=200,jitter_ms=50,duplicate=0.05,reorder=0.05,corrupt=0.01,drop=20:5``.

==============  =========================================================================
``loss``        probability that a frame is lost, 0..1
``latency_ms``  one-way delay added to every frame, ms (>= 0)
``jitter_ms``   the delay varies uniformly in ``latency_ms ± jitter_ms`` (clipped at 0);
                frames keep their order (like a serial link or a TCP stream), so the only
                reordering is what ``reorder`` asks for; on a busy link a frame then waits
                behind the slowest before it, so delays crowd towards latency + jitter
``duplicate``   probability that a frame is delivered twice, 0..1
``reorder``     probability that a frame is held back and delivered just after the next
                frame in the same direction (or after 100 ms if none follows), 0..1
``corrupt``     probability that one random bit of a frame is flipped, 0..1 (the
                receiver's CRC check then rejects it, as on a noisy serial line)
``drop=T:D``    the link is silent from ``T`` s for ``D`` s: nothing is delivered whose
                sending or due time falls in ``[T, T + D)``; may be given several times
==============  =========================================================================

Every item applies to BOTH directions unless prefixed ``rx.`` (vehicle → app) or ``tx.``
(app → vehicle): ``rx.loss=0.3,tx.latency_ms=100``. A prefixed item overrides the
unprefixed one for its direction, whatever the order.

Time ``t = 0`` of ``drop`` is the clock time of the **first byte** through the wrapper, in
either direction (:attr:`FaultyTransport.t0`), so ``drop=20:5`` means the same thing on a
dry run and on a network link that takes a while to come up.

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
from dataclasses import dataclass, field, fields, replace
from typing import Any

from gcs.clock import Clock
from gcs.link.codec import Codec, mavlink
from gcs.link.transport import OnData, Transport

__all__ = ["DirectionFaults", "FaultSpec", "FaultCounters", "FaultyTransport", "parse_spec", "wrap"]

DIRECTIONS = ("rx", "tx")
_PROB_KEYS = ("loss", "duplicate", "reorder", "corrupt")
_TIME_KEYS = ("latency_ms", "jitter_ms")
KEYS = _PROB_KEYS + _TIME_KEYS + ("drop",)

#: A reordered frame waits at most this long (s) for a following frame to overtake it.
REORDER_HOLD_S = 0.1
#: Release period (s) of the asyncio pump on network transports.
PUMP_PERIOD_S = 0.005


@dataclass(frozen=True)
class DirectionFaults:
    """The faults of one direction. Probabilities 0..1, times in s.

    Attributes
    ----------
    loss, duplicate, reorder, corrupt : float
        Per-frame probabilities.
    latency_s, jitter_s : float
        Added one-way delay and its uniform spread (s).
    drops : tuple of (start_s, duration_s)
        Silent windows, relative to the wrapper's first byte (s).
    """

    loss: float = 0.0
    latency_s: float = 0.0
    jitter_s: float = 0.0
    duplicate: float = 0.0
    reorder: float = 0.0
    corrupt: float = 0.0
    drops: tuple[tuple[float, float], ...] = ()

    @property
    def active(self) -> bool:
        return any(getattr(self, f.name) for f in fields(self))

    def silent(self, t_rel: float) -> bool:
        """Whether the link is in a drop window at ``t_rel`` s after the first byte."""
        return any(t0 <= t_rel < t0 + d for t0, d in self.drops)


@dataclass(frozen=True)
class FaultSpec:
    """Faults per direction: ``rx`` vehicle → app, ``tx`` app → vehicle."""

    rx: DirectionFaults = field(default_factory=DirectionFaults)
    tx: DirectionFaults = field(default_factory=DirectionFaults)
    text: str = ""

    def __str__(self) -> str:
        return self.text


def _number(key: str, value: str) -> float:
    try:
        v = float(value)
    except ValueError:
        raise ValueError(f"{key}={value!r}: not a number") from None
    if not math.isfinite(v):
        raise ValueError(f"{key}={value!r}: must be finite")
    return v


def _parse_drop(key: str, value: str) -> tuple[float, float]:
    start, sep, dur = value.partition(":")
    if not sep:
        raise ValueError(f"{key}={value!r}: expected START_S:DURATION_S, e.g. drop=20:5")
    t0, d = _number(key, start), _number(key, dur)
    if t0 < 0:
        raise ValueError(f"{key}={value!r}: start must be >= 0 s")
    if d <= 0:
        raise ValueError(f"{key}={value!r}: duration must be > 0 s")
    return (t0, d)


def parse_spec(spec: str) -> FaultSpec:
    """Parse a fault spec (see the module docstring).

    Raises
    ------
    ValueError
        With one line naming the bad item, on an empty spec, an unknown key, a repeated
        key, a value that is not a number, a probability outside 0..1, a negative time.
    """
    if not isinstance(spec, str) or not spec.strip():
        raise ValueError("empty fault spec (expected e.g. loss=0.3,latency_ms=200)")
    # per direction: key -> (value, prefixed?)
    nums: dict[str, dict[str, float]] = {"rx": {}, "tx": {}}  # DirectionFaults field -> value
    drops: dict[str, list[tuple[float, float]]] = {"rx": [], "tx": []}
    prefixed: dict[str, set[str]] = {"rx": set(), "tx": set()}
    seen: set[str] = set()
    for raw in spec.split(","):
        item = raw.strip()
        if not item:
            raise ValueError(f"{spec!r}: empty item (a stray comma?)")
        name, eq, value = item.partition("=")
        name, value = name.strip(), value.strip()
        if not eq or not value:
            raise ValueError(f"{item!r}: expected KEY=VALUE")
        direction, dot, key = name.partition(".")
        dirs: tuple[str, ...]
        if dot:
            if direction not in DIRECTIONS:
                raise ValueError(f"{item!r}: direction prefix must be rx. or tx., not {direction!r}")
            dirs = (direction,)
        else:
            key, dirs = name, DIRECTIONS
        if key not in KEYS:
            raise ValueError(f"{item!r}: unknown fault {key!r} (known: {', '.join(KEYS)})")
        if key != "drop":
            if name in seen:
                raise ValueError(f"{item!r}: {name} given twice")
            seen.add(name)
        if key == "drop":
            window = _parse_drop(key, value)
            for d in dirs:
                drops[d].append(window)
            continue
        v = _number(key, value)
        if key in _PROB_KEYS:
            if not 0.0 <= v <= 1.0:
                raise ValueError(f"{item!r}: {key} is a probability, expected 0..1")
        else:  # _TIME_KEYS, given in ms
            if v < 0:
                raise ValueError(f"{item!r}: {key} must be >= 0 ms")
            v = v / 1000.0
        attr = {"latency_ms": "latency_s", "jitter_ms": "jitter_s"}.get(key, key)
        for d in dirs:
            if dot or attr not in prefixed[d]:
                nums[d][attr] = v
            if dot:
                prefixed[d].add(attr)
    out = {}
    for d in DIRECTIONS:
        n = nums[d]
        out[d] = DirectionFaults(loss=n.get("loss", 0.0), latency_s=n.get("latency_s", 0.0),
                                 jitter_s=n.get("jitter_s", 0.0), duplicate=n.get("duplicate", 0.0),
                                 reorder=n.get("reorder", 0.0), corrupt=n.get("corrupt", 0.0),
                                 drops=tuple(sorted(drops[d])))
    return FaultSpec(rx=out["rx"], tx=out["tx"], text=spec.strip())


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
        if not hasattr(self.inner, "deliver"):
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
        deliver = getattr(self.inner, "deliver", None)
        if deliver is not None:
            deliver()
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


def with_direction(spec: FaultSpec, direction: str, faults: DirectionFaults) -> FaultSpec:
    """A copy of ``spec`` with one direction replaced (for tests building specs in code)."""
    if direction not in DIRECTIONS:
        raise ValueError(f"direction must be rx or tx, not {direction!r}")
    return replace(spec, rx=faults) if direction == "rx" else replace(spec, tx=faults)
