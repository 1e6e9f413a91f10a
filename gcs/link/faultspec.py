"""The fault-injection spec of :mod:`gcs.link.faults`: its grammar, parser and values.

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
either direction (:attr:`gcs.link.faults.FaultyTransport.t0`), so ``drop=20:5`` means the same thing on a
dry run and on a network link that takes a while to come up.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, fields, replace

__all__ = ["DIRECTIONS", "KEYS", "DirectionFaults", "FaultSpec", "parse_spec", "with_direction"]

DIRECTIONS = ("rx", "tx")
_PROB_KEYS = ("loss", "duplicate", "reorder", "corrupt")
_TIME_KEYS = ("latency_ms", "jitter_ms")
KEYS = _PROB_KEYS + _TIME_KEYS + ("drop",)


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


def with_direction(spec: FaultSpec, direction: str, faults: DirectionFaults) -> FaultSpec:
    """A copy of ``spec`` with one direction replaced (for tests building specs in code)."""
    if direction not in DIRECTIONS:
        raise ValueError(f"direction must be rx or tx, not {direction!r}")
    return replace(spec, rx=faults) if direction == "rx" else replace(spec, tx=faults)
