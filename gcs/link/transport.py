"""Byte transports behind one small interface, chosen by a mavutil-style connection string.

=====================  ======================================================================
``udpin:HOST:PORT``    listen; the peer is learned from the first datagram (BlueOS's default
                       endpoint sends to the topside at 14550)
``udpout:HOST:PORT``   send to HOST:PORT; replies arrive on the same socket
``tcp:HOST:PORT``      connect (ArduSub SITL's first serial port is tcp:127.0.0.1:5760);
                       redialled with back-off when it drops
``serial:PATH[:BAUD]`` a serial device (needs the ``serial`` extra: pyserial); a bare
                       ``/dev/...[:BAUD]`` or ``COMn[:BAUD]`` too
=====================  ======================================================================

The strings are parsed by :func:`gcs.link.endpoint.parse_endpoint` (also the profile's
``connection.url`` and ``--connect``), so every place accepts and refuses the same ones;
mavutil's ``udp:`` is refused with a hint to say ``udpin:`` or ``udpout:``.

A transport moves bytes only; framing, identity and counters live in :class:`gcs.link.Link`.
"""

from __future__ import annotations

import asyncio
import contextlib
import logging
from collections.abc import Callable
from typing import Any

from gcs.errors import LinkError
from gcs.link.endpoint import Endpoint, parse_endpoint

log = logging.getLogger(__name__)

OnData = Callable[[bytes], None]


class Transport:
    """Interface: ``open(on_data)``, ``write(bytes)``, ``close()``.

    ``on_reconnect`` (settable) is called after a dropped connection comes back, so the
    caller can assert stream rates again.
    """

    description = "transport"

    def __init__(self) -> None:
        self.connected = False
        self.reconnects = 0
        self.dropped_writes = 0
        self.on_reconnect: Callable[[], None] | None = None
        self.on_disconnect: Callable[[], None] | None = None

    async def open(self, on_data: OnData) -> None:
        raise NotImplementedError

    def write(self, data: bytes) -> None:
        raise NotImplementedError

    async def close(self) -> None:
        self.connected = False

    #: True when a simulated clock calls :meth:`deliver` between its steps (no event loop of its own)
    clock_driven = False

    def deliver(self) -> None:
        """Hook for a simulated clock: move what is due between its steps (sockets need none)."""


class _Datagram(asyncio.DatagramProtocol):
    def __init__(self, owner: UdpTransport) -> None:
        self.owner = owner

    def datagram_received(self, data: bytes, addr: tuple[str, int]) -> None:
        self.owner._received(data, addr)

    def error_received(self, exc: Exception) -> None:
        # ICMP port unreachable on udpout while the vehicle is not up yet: not fatal.
        log.debug("udp error: %s", exc)


class UdpTransport(Transport):
    """``udpin`` (bind and learn the peer) or ``udpout`` (send to a fixed peer)."""

    def __init__(self, host: str, port: int, listen: bool) -> None:
        super().__init__()
        self.host, self.port, self.listen = host, port, listen
        self.peer: tuple[str, int] | None = None if listen else (host, port)
        self.description = f"{'udpin' if listen else 'udpout'}:{host}:{port}"
        self._transport: asyncio.DatagramTransport | None = None
        self._on_data: OnData | None = None

    async def open(self, on_data: OnData) -> None:
        self._on_data = on_data
        loop = asyncio.get_running_loop()
        try:
            if self.listen:
                self._transport, _ = await loop.create_datagram_endpoint(
                    lambda: _Datagram(self), local_addr=(self.host, self.port)
                )
            else:
                self._transport, _ = await loop.create_datagram_endpoint(
                    lambda: _Datagram(self), remote_addr=(self.host, self.port)
                )
        except OSError as exc:
            raise LinkError(f"{self.description}: {exc.strerror or exc}") from None
        self.connected = not self.listen

    def _received(self, data: bytes, addr: tuple[str, int]) -> None:
        if self.listen and self.peer != addr:
            self.peer = addr
            self.connected = True
        if self._on_data is not None:
            self._on_data(data)

    def write(self, data: bytes) -> None:
        if self._transport is None or self.peer is None:
            self.dropped_writes += 1
            return
        if self.listen:
            self._transport.sendto(data, self.peer)
        else:
            self._transport.sendto(data)

    async def close(self) -> None:
        if self._transport is not None:
            self._transport.close()
        await super().close()


class TcpTransport(Transport):
    """TCP client, redialled with exponential back-off (0.25 s doubling to 4 s).

    Bytes are handed on in the protocol's ``buffer_updated``, in the event loop's callback
    for the socket, with no task in between: the sample loop's command leaves in the same
    callback that read the attitude.
    """

    def __init__(self, host: str, port: int, reconnect: bool = True) -> None:
        super().__init__()
        self.host, self.port, self.reconnect = host, port, reconnect
        self.description = f"tcp:{host}:{port}"
        self._transport: asyncio.Transport | None = None
        self._on_data: OnData | None = None
        self._task: asyncio.Task | None = None  # the redial, while the link is down
        self._closing = False
        self._gone: asyncio.Future[None] | None = None  # set when a close has finished

    async def _dial(self) -> None:
        loop = asyncio.get_running_loop()
        transport, _ = await loop.create_connection(lambda: _Stream(self), self.host, self.port)
        self._transport = transport
        self.connected = True

    async def open(self, on_data: OnData) -> None:
        self._on_data = on_data
        try:
            await self._dial()
        except OSError as exc:
            raise LinkError(f"{self.description}: {exc.strerror or exc}") from None

    def _received(self, data: bytes) -> None:
        if data and self._on_data is not None:
            self._on_data(data)

    def _lost(self) -> None:
        """EOF or error: the link dropped (or our close finished)."""
        self.connected = False
        self._transport = None
        if self._gone is not None and not self._gone.done():
            self._gone.set_result(None)
        if self._closing:
            return
        if self.on_disconnect:
            self.on_disconnect()
        if self.reconnect and not self._closing:
            self._task = asyncio.get_running_loop().create_task(self._redial(), name=self.description)

    async def _redial(self) -> None:
        backoff = 0.25
        while not self._closing:
            await asyncio.sleep(backoff)
            try:
                await self._dial()
            except OSError:
                backoff = min(backoff * 2, 4.0)
                continue
            self.reconnects += 1
            if self.on_reconnect:
                self.on_reconnect()
            return

    def write(self, data: bytes) -> None:
        if self._transport is None or self._transport.is_closing():
            self.dropped_writes += 1
            return
        self._transport.write(data)

    async def close(self) -> None:
        self._closing = True
        if self._transport is not None:
            self._gone = asyncio.get_running_loop().create_future()
            self._transport.close()  # flushes what is queued, then connection_lost
            with contextlib.suppress(asyncio.TimeoutError):
                await asyncio.wait_for(asyncio.shield(self._gone), 1.0)
            if self._transport is not None:
                self._transport.abort()
                self._transport = None
        if self._task is not None:
            self._task.cancel()
            with contextlib.suppress(asyncio.CancelledError, Exception):
                await self._task
        await super().close()


class _Stream(asyncio.BufferedProtocol):
    """Reads into one buffer of ours: a plain Protocol has asyncio allocate 256 KiB per read
    (its ``max_size``) for the few hundred bytes a telemetry burst carries."""

    BUFFER_SIZE = 65536

    def __init__(self, owner: TcpTransport) -> None:
        self.owner = owner
        self._buf = memoryview(bytearray(self.BUFFER_SIZE))

    def get_buffer(self, sizehint: int) -> memoryview:
        return self._buf

    def buffer_updated(self, nbytes: int) -> None:
        self.owner._received(bytes(self._buf[:nbytes]))

    def connection_lost(self, exc: Exception | None) -> None:
        self.owner._lost()


class SerialTransport(Transport):
    """A serial device read in a worker thread (pyserial, the ``serial`` extra)."""

    def __init__(self, path: str, baud: int) -> None:
        super().__init__()
        self.path, self.baud = path, baud
        self.description = f"{path}:{baud}"
        self._port: Any = None  # a serial.Serial (pyserial ships no types)
        self._task: asyncio.Task[None] | None = None

    async def open(self, on_data: OnData) -> None:
        try:
            import serial
        except ImportError:
            raise LinkError(
                f"{self.description}: serial links need pyserial (pip install 'bluerov-gcs[serial]')"
            ) from None
        try:
            port = serial.Serial(self.path, self.baud, timeout=0.05)
        except (OSError, ValueError) as exc:
            raise LinkError(f"{self.description}: {exc}") from None
        self._port = port
        self.connected = True
        loop = asyncio.get_running_loop()

        async def pump() -> None:
            while self.connected:
                data = await loop.run_in_executor(None, port.read, 4096)
                if data:
                    on_data(data)

        self._task = asyncio.create_task(pump())

    def write(self, data: bytes) -> None:
        if self._port is None:
            self.dropped_writes += 1
            return
        self._port.write(data)

    async def close(self) -> None:
        self.connected = False
        if self._task is not None:
            self._task.cancel()
            with contextlib.suppress(asyncio.CancelledError, Exception):
                await self._task
        if self._port is not None:
            self._port.close()
        await super().close()


def transport_for(endpoint: Endpoint) -> Transport:
    """The transport of a parsed connection string (``sitl`` has none: it is in-process)."""
    if endpoint.kind in ("udpin", "udpout") and endpoint.host is not None and endpoint.port is not None:
        return UdpTransport(endpoint.host, endpoint.port, listen=endpoint.kind == "udpin")
    if endpoint.kind == "tcp" and endpoint.host is not None and endpoint.port is not None:
        return TcpTransport(endpoint.host, endpoint.port)
    if endpoint.kind == "serial" and endpoint.device is not None:
        return SerialTransport(endpoint.device, endpoint.baud or 115200)
    raise LinkError(f"{endpoint.address!r}: no transport for the in-process simulator (use gcs dry-run)")


def parse_url(url: str) -> Transport:
    """Build the transport for a connection string, parsed by the one parser of the app
    (:func:`gcs.link.endpoint.parse_endpoint`, the profile's and ``--connect``'s).

    Raises
    ------
    gcs.errors.LinkError
        A string that parser refuses (the same one-line message), or ``sitl``.
    """
    try:
        endpoint = parse_endpoint(url)
    except ValueError as exc:
        raise LinkError(str(exc)) from None
    return transport_for(endpoint)
