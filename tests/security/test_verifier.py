"""Signed frames: what the codec sends, and how the Verifier classifies what it receives."""

from __future__ import annotations

import pytest

from gcs.link.codec import Codec, mavlink
from gcs.link.signing import NEW_STREAM_WINDOW, Check, Verifier, frame_is_signed, signature_block

from .conftest import KEY, OTHER_KEY, independently_verifies, signed_codec


def _hb():
    return mavlink.MAVLink_heartbeat_message(6, 8, 0, 0, 4, 3)


def test_codec_signs_with_link_id_and_increasing_timestamps():
    c = signed_codec(link_id=7, timestamp=5_000)
    frames = [c.encode(_hb()) for _ in range(3)]
    for i, f in enumerate(frames):
        assert frame_is_signed(f) and independently_verifies(f, KEY)
        link_id, ts, _sig = signature_block(f)
        assert (link_id, ts) == (7, 5_000 + i)
    c.advance_signing_timestamp(100)  # never backwards
    assert signature_block(c.encode(_hb()))[1] == 5_003
    c.advance_signing_timestamp(9_000)
    assert signature_block(c.encode(_hb()))[1] == 9_000
    c.disable_signing()
    f = c.encode(_hb())
    assert not frame_is_signed(f) and signature_block(f) is None


def test_decode_keeps_signed_frames_whole_and_does_not_judge_them():
    f = signed_codec(key=OTHER_KEY).encode(_hb())
    (m,) = Codec(1, 1).decode(f)
    assert bytes(m.get_msgbuf()) == f  # the signature block is kept for the Verifier


def test_verifier_outcomes():
    v = Verifier(KEY, timestamp=10**12)
    good = signed_codec(timestamp=10**12)
    f1 = good.encode(_hb())
    assert v.check(f1) is Check.OK
    assert v.check(f1) is Check.REPLAY  # the same frame again
    assert v.check(good.encode(_hb())) is Check.OK  # the next one is newer
    assert v.check(Codec(255, 190).encode(_hb())) is Check.UNSIGNED
    assert v.check(signed_codec(key=OTHER_KEY, timestamp=10**12 + 50).encode(_hb())) is Check.BAD_SIGNATURE
    tampered = bytearray(good.encode(_hb()))
    tampered[12] ^= 0x01  # a payload bit
    assert v.check(bytes(tampered)) is Check.BAD_SIGNATURE
    # a new stream (other compid) more than 60 s behind our time
    old = signed_codec(compid=191, timestamp=10**12 - NEW_STREAM_WINDOW - 10)
    assert v.check(old.encode(_hb())) is Check.OLD_STREAM
    recent = signed_codec(compid=192, timestamp=10**12 - NEW_STREAM_WINDOW + 10)
    assert v.check(recent.encode(_hb())) is Check.OK
    assert v.counts == {Check.OK: 3, Check.REPLAY: 1, Check.UNSIGNED: 1, Check.BAD_SIGNATURE: 2,
                        Check.OLD_STREAM: 1}


def test_a_forged_frame_cannot_lock_out_the_genuine_stream():
    """A wrong signature with a far-future timestamp must not move the stream's timestamp
    (pymavlink's own check records it before comparing signatures)."""
    v = Verifier(KEY, timestamp=10**12)
    genuine = signed_codec(timestamp=10**12)
    assert v.check(genuine.encode(_hb())) is Check.OK
    forged = signed_codec(key=OTHER_KEY, timestamp=2**47)
    assert v.check(forged.encode(_hb())) is Check.BAD_SIGNATURE
    assert v.check(genuine.encode(_hb())) is Check.OK
    assert v.timestamp == 10**12 + 1  # raised by accepted frames only


def test_accepted_timestamps_raise_ours():
    v = Verifier(KEY, timestamp=1_000)
    assert v.check(signed_codec(timestamp=50_000).encode(_hb())) is Check.OK
    assert v.timestamp == 50_000


def test_verifier_never_shows_its_key():
    v = Verifier(KEY)
    for text in (repr(v), str(v)):
        assert KEY.hex() not in text and repr(KEY) not in text
    assert v.matches(KEY) and not v.matches(OTHER_KEY)
    with pytest.raises(ValueError, match="32 bytes"):
        Verifier(KEY[:16])
