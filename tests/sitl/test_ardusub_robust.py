"""Conformance: the simulated ArduSub survives garbage, split frames and odd input."""

from __future__ import annotations

import numpy as np
import pytest

from gcs.link.codec import Codec, mavlink


def _arm_cmd(codec):
    return codec.encode(mavlink.MAVLink_command_long_message(1, 1, 400, 0, 1, 21196, 0, 0, 0, 0, 0))


def test_garbage_is_counted_and_valid_frames_still_work(gcs):
    rng = np.random.default_rng(1)
    junk = bytes(rng.integers(0, 256, 300, dtype=np.uint8).tolist()).replace(b"\xfd", b"\x00")
    gcs.vehicle.receive(junk + _arm_cmd(gcs.tx) + junk)
    assert gcs.vehicle.armed
    assert gcs.vehicle.stats["bad_bytes"] >= 300
    assert gcs.of_type(gcs.poll(), "COMMAND_ACK")[0].result == mavlink.MAV_RESULT_ACCEPTED


def test_frames_split_across_receive_calls(gcs):
    data = _arm_cmd(gcs.tx)
    for b in data:  # one byte at a time
        gcs.vehicle.receive(bytes([b]))
    assert gcs.vehicle.armed
    assert gcs.vehicle.stats["rx"] == 1


def test_corrupted_crc_is_dropped(gcs):
    data = bytearray(_arm_cmd(gcs.tx))
    data[-1] ^= 0xFF
    gcs.vehicle.receive(bytes(data))
    assert not gcs.vehicle.armed
    assert gcs.vehicle.stats["bad_bytes"] > 0 and gcs.vehicle.stats["rx"] == 0


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_random_bytes_never_raise(vehicle, seed):
    rng = np.random.default_rng(seed)
    for _ in range(50):
        vehicle.receive(bytes(rng.integers(0, 256, 2000, dtype=np.uint8).tolist()))
        vehicle.advance(0.05)
    assert vehicle.stats["bad_bytes"] > 0
    assert Codec(255, 190).decode(vehicle.read_outgoing())  # still streaming


def test_mavlink1_frames_are_not_obeyed(gcs):
    """ArduSub is spoken to in MAVLink 2; a v1 arm command from pymavlink v1 is not needed to work,
    but it must not break the link."""
    v1 = bytes([0xFE, 33, 0, 255, 190, 76]) + bytes(33) + b"\x00\x00"
    gcs.vehicle.receive(v1 + _arm_cmd(gcs.tx))
    assert gcs.vehicle.armed


def test_unhandled_messages_are_counted(gcs):
    gcs.send(mavlink.MAVLink_system_time_message(0, 0))
    assert gcs.vehicle.stats["unhandled"] == 1 and gcs.vehicle.stats["rx"] == 1


def test_advance_rejects_negative_time(vehicle):
    with pytest.raises(ValueError, match="dt"):
        vehicle.advance(-0.1)


def test_fractional_ticks_are_carried(vehicle):
    for _ in range(10):
        vehicle.advance(0.003)
    assert vehicle.time_s - vehicle.boot_elapsed_s == pytest.approx(0.03)
    assert vehicle.sim.time_s == pytest.approx(vehicle.time_s - vehicle.boot_elapsed_s)


def test_undrained_link_is_bounded(vehicle):
    extra = vehicle.add_link()
    for _ in range(60):
        vehicle.advance(1.0)
        vehicle.read_outgoing(0)
    assert len(vehicle.read_outgoing(extra)) < 5 << 20


# Signing (SETUP_SIGNING, signed links) is tested in tests/security/.
