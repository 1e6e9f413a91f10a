"""Helpers for the security tests: keys, independent signature checks, byte-level GCSs."""

from __future__ import annotations

import hashlib
from pathlib import Path

import pytest

from gcs.link.codec import Codec, mavlink

ROOT = Path(__file__).resolve().parents[2]
PROFILES = ROOT / "profiles"

KEY = bytes(range(1, 33))  #: a test key (never all zero)
OTHER_KEY = hashlib.sha256(b"not our key").digest()


def split_frames(data: bytes) -> list[tuple[object, bytes]]:
    """(message, frame bytes) for every valid frame in ``data``, with a fresh codec."""
    return [(m, bytes(m.get_msgbuf())) for m in Codec(0, 0).decode(data)]


def tlog_frames(path: Path) -> list[bytes]:
    """The frames of a .tlog (8-byte time stamp before each frame), split independently."""
    raw = path.read_bytes()
    out, i = [], 0
    while i + 8 < len(raw):
        i += 8  # time stamp
        magic = raw[i]
        assert magic == 0xFD, f"not a MAVLink 2 frame at byte {i}"
        n = 10 + raw[i + 1] + 2 + (13 if raw[i + 2] & 1 else 0)
        out.append(raw[i:i + n])
        i += n
    assert i == len(raw)
    return out


def independently_verifies(frame: bytes, key: bytes) -> bool:
    """The MAVLink 2 signature rule written out: SHA-256(key + frame[:-6])[:6] == frame[-6:]."""
    return bool(frame[2] & 1) and hashlib.sha256(key + frame[:-6]).digest()[:6] == frame[-6:]


def signed_codec(sysid: int = 255, compid: int = 190, key: bytes = KEY, link_id: int = 0,
                 timestamp: int = 10**12) -> Codec:
    c = Codec(sysid, compid)
    c.enable_signing(key, link_id, timestamp)
    return c


class ByteGCS:
    """A ground station writing bytes to one link of an ``ArduSubVehicle``."""

    def __init__(self, vehicle, codec: Codec, link: int = 0):
        self.vehicle, self.codec, self.link = vehicle, codec, link
        self.rx = Codec(codec.sysid, codec.compid)

    def send(self, msg) -> None:
        self.vehicle.receive(self.codec.encode(msg), self.link)

    def manual(self, z=500, x=0, y=0, r=0) -> None:
        self.send(mavlink.MAVLink_manual_control_message(1, x, y, z, r, 0))

    def command(self, command, *p):
        p = list(p) + [0.0] * (7 - len(p))
        self.send(mavlink.MAVLink_command_long_message(1, 1, command, 0, *p))

    def arm(self):
        self.command(mavlink.MAV_CMD_COMPONENT_ARM_DISARM, 1, 0)

    def setup_signing(self, key: bytes, ts: int = 10**12) -> None:
        self.send(mavlink.MAVLink_setup_signing_message(1, 1, list(key), ts))

    def frames(self) -> list[tuple[object, bytes]]:
        return split_frames(self.vehicle.read_outgoing(self.link))


@pytest.fixture
def paper_profile():
    from gcs.profile import load_profile

    def load(name="paper-smcft-tb5.yaml", **overrides):
        return load_profile(PROFILES / name, overrides=overrides or None)

    return load
