"""ArduPilot SITL's servo packet (``SIM_JSON``): what the firmware sends every physics frame.

Little-endian, packed::

    uint16 magic         18458 (16 channels) or 29569 (32 channels, SERVO_32_ENABLE = 1)
    uint16 frame_rate    Hz: the frame is 1 / frame_rate seconds of physics (SIM_RATE_HZ)
    uint32 frame_count   +1 per frame; back to 0 when the firmware restarts
    uint16 pwm[16|32]    servo outputs (us), SERVO1 first
"""

from __future__ import annotations

import struct
from collections.abc import Sequence
from dataclasses import dataclass

__all__ = ["SERVO_MAGIC_16", "SERVO_MAGIC_32", "ServoPacket", "ServoPacketError", "parse_servo_packet",
           "pack_servo_packet"]

SERVO_MAGIC_16 = 18458  #: magic of the 16-channel servo packet
SERVO_MAGIC_32 = 29569  #: magic of the 32-channel servo packet (SERVO_32_ENABLE = 1)
_PACKET_16 = struct.Struct("<HHI16H")  # 40 bytes
_PACKET_32 = struct.Struct("<HHI32H")  # 72 bytes
_LAYOUTS = {_PACKET_16.size: (SERVO_MAGIC_16, _PACKET_16), _PACKET_32.size: (SERVO_MAGIC_32, _PACKET_32)}


class ServoPacketError(ValueError):
    """A datagram that is not an ArduPilot SITL servo packet (the message says why)."""


@dataclass(frozen=True)
class ServoPacket:
    """One decoded servo packet.

    Attributes
    ----------
    frame_rate_hz : int
        Physics frames per second the firmware runs at (SIM_RATE_HZ); > 0.
    frame_count : int
        The firmware's frame counter (uint32).
    pwm_us : tuple of int
        16 or 32 servo outputs (us), SERVO1 first.
    """

    frame_rate_hz: int
    frame_count: int
    pwm_us: tuple[int, ...]


def parse_servo_packet(data: bytes) -> ServoPacket:
    """Decode a servo packet (16 or 32 channels, told apart by size and magic).

    Raises
    ------
    ServoPacketError
        Wrong size, wrong magic for that size, or a frame rate of 0.
    """
    layout = _LAYOUTS.get(len(data))
    if layout is None:
        raise ServoPacketError(f"{len(data)} bytes: a servo packet is {_PACKET_16.size} or "
                               f"{_PACKET_32.size} bytes")
    magic, fmt = layout
    fields = fmt.unpack(data)
    if fields[0] != magic:
        raise ServoPacketError(f"magic {fields[0]}: expected {magic} for a {len(data)}-byte packet")
    if fields[1] == 0:
        raise ServoPacketError("frame rate 0 Hz")
    return ServoPacket(int(fields[1]), int(fields[2]), tuple(int(x) for x in fields[3:]))


def pack_servo_packet(frame_rate_hz: int, frame_count: int, pwm_us: Sequence[float]) -> bytes:
    """Encode a servo packet as the firmware does (16 or 32 values in ``pwm_us``).

    For replaying recorded frame sequences and for test "firmware"; the inverse of
    :func:`parse_servo_packet`.
    """
    pwm = [int(round(x)) for x in pwm_us]
    if len(pwm) == 16:
        return _PACKET_16.pack(SERVO_MAGIC_16, int(frame_rate_hz), int(frame_count), *pwm)
    if len(pwm) == 32:
        return _PACKET_32.pack(SERVO_MAGIC_32, int(frame_rate_hz), int(frame_count), *pwm)
    raise ValueError(f"pwm_us: expected 16 or 32 values, got {len(pwm)}")
