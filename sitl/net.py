"""Network helpers shared by the simulator's servers: the one endpoint parser, the loopback check.

Both the MAVLink server (:mod:`sitl.server`) and the JSON-physics server
(:mod:`sitl.json_physics`) import this module; neither imports the other for it.
"""

from __future__ import annotations

import ipaddress

__all__ = ["SCHEMES", "parse_endpoint", "is_loopback"]

#: Scheme prefixes recognised (and refused when they are not the expected one).
SCHEMES = ("tcp", "udp", "udpout", "udpin", "serial")


def parse_endpoint(text: str, scheme: str | None = None, *,
                   default_host: str | None = None) -> tuple[str, int]:
    """``[scheme:]HOST:PORT`` -> (host, port); ``ValueError`` with the reason otherwise.

    Parameters
    ----------
    text : str
        The endpoint. There is no IPv6 form: a host containing ``:`` is refused, so the
        all-interfaces ``::`` cannot slip past the loopback check.
    scheme : str, optional
        The only scheme prefix accepted (the prefix itself is optional); another known
        prefix is refused.
    default_host : str, optional
        When given, a bare ``PORT`` means ``default_host:PORT`` (the form ``[HOST:]PORT``).
    """
    body = text
    if scheme is not None:
        head, _sep, rest = text.partition(":")
        if head in SCHEMES:
            if head != scheme:
                raise ValueError(f"{text!r}: expected {scheme}:HOST:PORT")
            body = rest
    prefix = f"{scheme}:" if scheme and default_host is None else ""
    form = prefix + ("[HOST:]PORT" if default_host is not None else "HOST:PORT")
    parts = body.split(":")
    if len(parts) == 1 and default_host is not None:
        parts = [default_host, parts[0]]
    if len(parts) != 2 or not parts[0]:
        raise ValueError(f"{text!r}: expected {form}")
    try:
        port = int(parts[1])
    except ValueError:
        raise ValueError(f"{text!r}: port must be a number") from None
    if not 0 <= port <= 65535:
        raise ValueError(f"{text!r}: port must be in 0..65535")
    return parts[0], port


def is_loopback(host: str) -> bool:
    """True for ``localhost`` and loopback IP literals; False for any other name."""
    if host == "localhost":
        return True
    try:
        return ipaddress.ip_address(host).is_loopback
    except ValueError:
        return False  # a name that could resolve anywhere
