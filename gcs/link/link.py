"""The MAVLink link: our identity, the vehicle's identity, counters, the tlog, dispatch.

Every frame in and out passes here as real MAVLink 2 bytes (the in-process simulator too).
The first SUBMARINE heartbeat fixes the vehicle's sysid (unless configured); traffic from
other systems is ignored and counted, except that another ground station sending pilot
input is remembered, because its commands would interleave with ours on the vehicle.
"""

from __future__ import annotations

import logging
import struct
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import BinaryIO

from gcs.clock import Clock
from gcs.link.codec import GCS_COMPID, GCS_SYSID, Codec, mavlink
from gcs.link.transport import Transport

log = logging.getLogger(__name__)

Handler = Callable[[object, float], None]  # (message, receive time on the clock)

#: Messages by which another ground station drives a vehicle.
_PILOT_MSGS = frozenset({"MANUAL_CONTROL", "RC_CHANNELS_OVERRIDE"})


class TlogWriter:
    """The standard .tlog format: each frame prefixed by its 8-byte big-endian Unix time in us."""

    def __init__(self, fh: BinaryIO, clock: Clock) -> None:
        self.fh = fh
        self.clock = clock
        self._epoch_us = clock.wall_epoch_s() * 1e6

    def write(self, frame: bytes, t: float | None = None) -> None:
        now = self.clock.now() if t is None else t
        self.fh.write(struct.pack(">Q", int(self._epoch_us + now * 1e6)) + frame)

    def flush(self) -> None:
        self.fh.flush()


@dataclass
class LinkStats:
    rx: int = 0  #: valid frames from the vehicle
    tx: int = 0  #: frames we sent
    bad_bytes: int = 0  #: garbage discarded by the codec
    foreign: int = 0  #: valid frames from other systems, ignored
    other_gcs: dict[int, float] = field(default_factory=dict)  #: sysid -> last time it sent pilot input


class Link:
    """A MAVLink 2 connection to one vehicle.

    Parameters
    ----------
    transport : Transport
        Where the bytes go (network, serial, or the in-process simulator).
    clock : Clock
        Stamps every received message (seconds on the clock's base).
    sysid, compid : int
        Our identity; sysid must equal the vehicle's GCS sysid parameter or ArduSub ignores
        our pilot input.
    vehicle_sysid : int or None
        Fix the vehicle's sysid; None learns it from the first submarine heartbeat.
    """

    def __init__(
        self,
        transport: Transport,
        clock: Clock,
        sysid: int = GCS_SYSID,
        compid: int = GCS_COMPID,
        vehicle_sysid: int | None = None,
    ) -> None:
        self.transport = transport
        self.clock = clock
        self.codec = Codec(sysid, compid)
        self.vehicle_sysid = vehicle_sysid
        self.vehicle_compid: int | None = None
        self.stats = LinkStats()
        self.tlog: TlogWriter | None = None
        self._handlers: list[Handler] = []
        self.closed = False

    # -- identity ---------------------------------------------------------------------------
    @property
    def sysid(self) -> int:
        return self.codec.sysid

    @property
    def compid(self) -> int:
        return self.codec.compid

    # -- plumbing ---------------------------------------------------------------------------
    def subscribe(self, handler: Handler) -> Callable[[], None]:
        """Call ``handler(msg, t_rx)`` for every message from the vehicle; returns an unsubscribe."""
        self._handlers.append(handler)
        return lambda: self._handlers.remove(handler) if handler in self._handlers else None

    async def open(self) -> None:
        await self.transport.open(self.feed)

    async def close(self) -> None:
        self.closed = True
        await self.transport.close()
        if self.tlog is not None:
            self.tlog.flush()

    def feed(self, data: bytes, t_rx: float | None = None) -> None:
        """Bytes from the transport. Never raises on bad input."""
        if self.closed:
            return
        t = self.clock.now() if t_rx is None else t_rx
        before = self.codec.bad_bytes
        msgs = self.codec.decode(data)
        self.stats.bad_bytes += self.codec.bad_bytes - before
        for msg in msgs:
            if self.tlog is not None:
                self.tlog.write(bytes(msg.get_msgbuf()), t)
            src = msg.get_srcSystem()
            mtype = msg.get_type()
            if self.vehicle_sysid is None:
                if mtype == "HEARTBEAT" and msg.type == mavlink.MAV_TYPE_SUBMARINE:
                    self.vehicle_sysid = src
                    self.vehicle_compid = msg.get_srcComponent()
                    log.info("vehicle is sysid %d", src)
                else:
                    self.stats.foreign += 1
                    continue
            if src != self.vehicle_sysid:
                self.stats.foreign += 1
                if mtype in _PILOT_MSGS and src != self.sysid:
                    self.stats.other_gcs[src] = t
                continue
            if self.vehicle_compid is None and mtype == "HEARTBEAT":
                self.vehicle_compid = msg.get_srcComponent()
            self.stats.rx += 1
            for handler in list(self._handlers):
                handler(msg, t)

    def send(self, msg) -> bytes:  # noqa: ANN001
        """Encode and send one message; returns the frame (as written to the tlog)."""
        frame = self.codec.encode(msg)
        if self.closed:
            return frame
        self.stats.tx += 1
        if self.tlog is not None:
            self.tlog.write(frame)
        self.transport.write(frame)
        return frame

    @property
    def target(self) -> tuple[int, int]:
        """(sysid, compid) to address the vehicle; (1, 1) before it is known."""
        return (self.vehicle_sysid or 1, self.vehicle_compid or 1)
