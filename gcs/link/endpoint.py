"""Connection strings: the one parser of ``connection.url`` / ``--connect`` (and its result).

Used by the profile (``connection.url``), the transports (:func:`gcs.link.transport.parse_url`)
and the command line, so every place accepts and refuses the same spellings with the same
one-line message.
"""

from __future__ import annotations

import re
from dataclasses import dataclass


@dataclass(frozen=True)
class Endpoint:
    """A parsed ``connection.url`` (derived, never written in YAML itself).

    Attributes
    ----------
    kind : str
        ``"sitl"`` (in-process simulator), ``"udpin"``, ``"udpout"``, ``"tcp"`` or
        ``"serial"``.
    host, port : str or None, int or None
        For the network kinds.
    device, baud : str or None, int or None
        For ``serial`` (baud defaults to 115200).
    """

    kind: str
    host: str | None = None
    port: int | None = None
    device: str | None = None
    baud: int | None = None

    @property
    def address(self) -> str:
        """The address in pymavlink's ``mavlink_connection`` spelling (``sitl`` as is)."""
        if self.kind in ("udpin", "udpout", "tcp"):
            return f"{self.kind}:{self.host}:{self.port}"
        if self.kind == "serial":
            return str(self.device)
        return self.kind


_URL_FORMS = (
    "expected 'sitl', udpin:HOST:PORT, udpout:HOST:PORT, tcp:HOST:PORT or "
    "serial:PATH[:BAUD]"
)


def _show(value: object) -> str:
    """A short rendering of a value for the error message (YAML-flavoured for None)."""
    if value is None:
        return "null"
    text = repr(value)
    return text if len(text) <= 50 else text[:47] + "...'"


def parse_endpoint(url: object) -> Endpoint:
    """Parse a connection string.

    Parameters
    ----------
    url : str
        ``"sitl"``, ``udpin:HOST:PORT``, ``udpout:HOST:PORT``, ``tcp:HOST:PORT``,
        ``serial:PATH[:BAUD]``, or a bare serial device ``/dev/...[:BAUD]`` /
        ``COMn[:BAUD]``.

    Raises
    ------
    ValueError
        With a one-line description of what was expected.
    """
    if not isinstance(url, str) or not url.strip():
        raise ValueError(f"{_URL_FORMS}, got {_show(url)}")
    text = url.strip()
    if text != url or any(c.isspace() for c in text):
        raise ValueError(f"{_URL_FORMS}, got {_show(url)} (no spaces allowed)")
    if text == "sitl":
        return Endpoint("sitl")
    scheme, sep, rest = text.partition(":")
    if sep and scheme in ("udpin", "udpout", "tcp"):
        host, sep2, port_text = rest.rpartition(":")
        if not sep2 or not host:
            raise ValueError(f"{_URL_FORMS}, got {_show(url)} (missing HOST or PORT)")
        if not port_text.isdigit() or not 1 <= int(port_text) <= 65535:
            raise ValueError(f"port must be an integer in 1..65535, got {_show(port_text)} in {_show(url)}")
        return Endpoint(scheme, host=host, port=int(port_text))
    if sep and scheme == "udp":
        raise ValueError(f"{_URL_FORMS}, got {_show(url)} (say udpin: or udpout:)")
    if sep and scheme == "serial":
        device_text = rest
    elif text.startswith("/") or re.fullmatch(r"COM\d+(:\d+)?", text, flags=re.IGNORECASE):
        device_text = text
    else:
        raise ValueError(f"{_URL_FORMS}, got {_show(url)}")
    device, baud = device_text, 115200
    head, sep3, tail = device_text.rpartition(":")
    if sep3 and tail.isdigit():
        device, baud = head, int(tail)
        if baud <= 0:
            raise ValueError(f"baud rate must be a positive integer, got {tail} in {_show(url)}")
    if not device:
        raise ValueError(f"{_URL_FORMS}, got {_show(url)} (missing serial device path)")
    return Endpoint("serial", device=device, baud=baud)
