"""MAVLink 2 message signing: keys, timestamps, and checking signed frames.

A signed MAVLink 2 frame has bit 0 of ``incompat_flags`` set and ends in a 13-byte block:
``link_id`` (1 byte), ``timestamp`` (6 bytes, little-endian, 10 us units since
2015-01-01 00:00 UTC) and the first 6 bytes of SHA-256(key + frame up to and including the
timestamp). A receiver accepts a frame when the signature matches and the timestamp is
newer than the last one seen on that *stream* (link_id, sysid, compid); a stream it has not
seen yet must not be more than one minute older than the receiver's own timestamp
(MAVLink's signing specification, as ArduPilot and pymavlink implement it).

Outgoing frames are signed by pymavlink inside :class:`gcs.link.codec.Codec` (its
``MAVLink.signing`` state); this module checks incoming frames itself so that the link can
tell *unsigned* from *wrongly signed* from *replayed* and count each, and so that a bad
signature never moves a stream's timestamp (pymavlink's own check records the timestamp
before comparing signatures).

Keys are 32 bytes. :func:`load_key` reads one from a file (32 raw bytes, or 64 hex
characters) or derives it from a passphrase with SHA-256, as MAVProxy's ``signing``
module does. Nothing here logs or formats a key: :class:`Verifier`'s repr hides it, and
error messages describe a key file's shape, never its content.

Pure code: no I/O except :func:`load_key` reading the file it is given, no clock reads
(timestamps are arguments; :func:`signing_timestamp` converts a Unix time).
"""

from __future__ import annotations

import enum
import hashlib
import hmac
from dataclasses import dataclass, field
from pathlib import Path

__all__ = [
    "KEY_LEN", "SIGNATURE_BLOCK_LEN", "IFLAG_SIGNED", "EPOCH_2015_UNIX_S", "NEW_STREAM_WINDOW",
    "load_key", "passphrase_to_key", "signing_timestamp", "is_disable_key",
    "frame_is_signed", "signature_block", "signature_of", "Check", "Verifier",
]

KEY_LEN = 32  #: bytes in a MAVLink 2 signing key
SIGNATURE_BLOCK_LEN = 13  #: link_id (1) + timestamp (6) + signature (6)
IFLAG_SIGNED = 0x01  #: MAVLINK_IFLAG_SIGNED in incompat_flags
EPOCH_2015_UNIX_S = 1420070400  #: 2015-01-01 00:00:00 UTC, the signing timestamps' origin (s)
TIMESTAMP_UNITS_PER_S = 100_000  #: signing timestamps count 10 us
#: a stream not seen before may be at most this much older than our own timestamp (60 s)
NEW_STREAM_WINDOW = 60 * TIMESTAMP_UNITS_PER_S
_V2_MAGIC = 0xFD
_V2_HEADER_LEN = 10


def passphrase_to_key(passphrase: str | bytes) -> bytes:
    """The 32-byte key MAVProxy derives from a passphrase: SHA-256 of its UTF-8 bytes."""
    raw = passphrase.encode("utf-8") if isinstance(passphrase, str) else bytes(passphrase)
    return hashlib.sha256(raw).digest()


def load_key(file: str | Path | None = None, passphrase: str | bytes | None = None) -> bytes:
    """Load a signing key from ``file`` or derive it from ``passphrase`` (exactly one of them).

    Parameters
    ----------
    file : path, optional
        32 raw bytes, or 64 hexadecimal characters (optionally followed by a newline or
        other trailing whitespace).
    passphrase : str or bytes, optional
        Turned into a key with SHA-256 (MAVProxy's ``signing key PASSPHRASE``).

    Returns
    -------
    bytes
        The 32-byte key.

    Raises
    ------
    ValueError
        One line naming the problem (neither or both given, empty passphrase, a file of the
        wrong size or format). The message never contains key material.
    OSError
        The file cannot be read.
    """
    if passphrase is not None and file is None:
        if len(passphrase) == 0:
            raise ValueError("the passphrase is empty")
        return passphrase_to_key(passphrase)
    if file is None or passphrase is not None:
        raise ValueError("give either a key file or a passphrase (exactly one)")
    data = Path(file).read_bytes()
    if len(data) == KEY_LEN:
        # Exactly 32 bytes is a raw key, even if those bytes happen to be hex digits.
        return data
    text = data.strip()
    if len(text) == 2 * KEY_LEN:
        try:
            return bytes.fromhex(text.decode("ascii"))
        except (UnicodeDecodeError, ValueError):
            raise ValueError(f"key file {file}: 64 characters but not hexadecimal") from None
    raise ValueError(
        f"key file {file}: expected 32 raw bytes or 64 hex characters, got {len(data)} bytes"
    )


def signing_timestamp(unix_time_s: float) -> int:
    """A signing timestamp (10 us units since 2015-01-01 UTC) for a Unix time in s; 0 before 2015."""
    return max(0, int((unix_time_s - EPOCH_2015_UNIX_S) * TIMESTAMP_UNITS_PER_S))


def is_disable_key(key: bytes, initial_timestamp: int) -> bool:
    """True for SETUP_SIGNING's "disable signing": an all-zero key **and** a zero timestamp.

    That is the message definition's and ArduPilot's rule (GCS_Signing.cpp); a zero key with
    a non-zero timestamp is installed as a (weak) key.
    """
    return initial_timestamp == 0 and not any(key)


def frame_is_signed(frame: bytes) -> bool:
    """True when ``frame`` is MAVLink 2 with the signed flag in ``incompat_flags``."""
    return len(frame) > 2 and frame[0] == _V2_MAGIC and bool(frame[2] & IFLAG_SIGNED)


def signature_block(frame: bytes) -> tuple[int, int, bytes] | None:
    """``(link_id, timestamp, signature)`` of a signed frame; None if it carries no signature."""
    if not frame_is_signed(frame) or len(frame) < _V2_HEADER_LEN + 2 + SIGNATURE_BLOCK_LEN:
        return None
    block = frame[-SIGNATURE_BLOCK_LEN:]
    return block[0], int.from_bytes(block[1:7], "little"), bytes(block[7:])


def signature_of(frame_without_signature: bytes, key: bytes) -> bytes:
    """The 6-byte signature: SHA-256(key + header + payload + CRC + link_id + timestamp)[:6]."""
    return hashlib.sha256(bytes(key) + bytes(frame_without_signature)).digest()[:6]


class Check(enum.Enum):
    """Outcome of checking one incoming frame (see :meth:`Verifier.check`)."""

    OK = "ok"  #: signed with our key, timestamp new
    UNSIGNED = "unsigned"  #: no signature at all (MAVLink 1, or MAVLink 2 without the flag)
    BAD_SIGNATURE = "bad_signature"  #: signed, but not with our key (or altered)
    REPLAY = "replay"  #: a good signature whose timestamp is not newer than the stream's last
    OLD_STREAM = "old_stream"  #: a good signature on a new stream more than 60 s behind us


@dataclass(repr=False)
class Verifier:
    """Checks incoming signed frames against one key, with replay protection per stream.

    Parameters
    ----------
    key : bytes
        The 32-byte secret.
    timestamp : int
        Our current signing timestamp (10 us units since 2015-01-01); raised to every
        accepted frame's timestamp, as the specification asks, and read by the caller to
        stamp what it sends next.

    Attributes
    ----------
    streams : dict
        Last accepted timestamp per (link_id, sysid, compid).
    counts : dict of Check to int
        How many frames got each outcome.
    """

    key: bytes
    timestamp: int = 0
    streams: dict[tuple[int, int, int], int] = field(default_factory=dict)
    counts: dict[Check, int] = field(default_factory=lambda: dict.fromkeys(Check, 0))

    def __post_init__(self) -> None:
        self.key = bytes(self.key)
        if len(self.key) != KEY_LEN:
            raise ValueError(f"a signing key is {KEY_LEN} bytes, got {len(self.key)}")

    def __repr__(self) -> str:  # never show the key
        return f"Verifier(key=<{KEY_LEN} bytes hidden>, timestamp={self.timestamp}, streams={len(self.streams)})"

    def matches(self, key: bytes) -> bool:
        """True if ``key`` is this verifier's key (compared in constant time)."""
        return hmac.compare_digest(self.key, bytes(key))

    def check(self, frame: bytes) -> Check:
        """Classify one complete frame (as decoded: header to signature) and count it.

        Only an :attr:`Check.OK` frame moves its stream's timestamp (and ours): a forged or
        corrupted frame must not be able to lock a genuine stream out.
        """
        result = self._check(bytes(frame))
        self.counts[result] += 1
        return result

    def _check(self, frame: bytes) -> Check:
        sig = signature_block(frame)
        if sig is None:
            return Check.UNSIGNED
        link_id, ts, got = sig
        want = signature_of(frame[:-6], self.key)
        if not hmac.compare_digest(want, got):
            return Check.BAD_SIGNATURE
        stream = (link_id, frame[5], frame[6])  # (link_id, sysid, compid)
        last = self.streams.get(stream)
        if last is not None:
            if ts <= last:
                return Check.REPLAY
        elif ts + NEW_STREAM_WINDOW < self.timestamp:
            return Check.OLD_STREAM
        self.streams[stream] = ts
        self.timestamp = max(self.timestamp, ts)
        return Check.OK
