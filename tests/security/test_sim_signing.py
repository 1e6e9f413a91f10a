"""The simulated ArduSub with signing on: signs what it sends, obeys only correctly signed input."""

from __future__ import annotations

import numpy as np
from numpy.testing import assert_allclose

from gcs.link.codec import Codec, mavlink
from gcs.link.signing import Check, Verifier
from sitl.ardusub import ArduSubVehicle
from sitl.model import BlueROV2Sim

from .conftest import KEY, OTHER_KEY, ByteGCS, independently_verifies, signed_codec

TS0 = 10**12


def _vehicle(**kw) -> ArduSubVehicle:
    return ArduSubVehicle(BlueROV2Sim(seed=3, initial_depth_m=2.0), seed=3, **kw)


def _signed_and_armed(**kw):
    """A vehicle with our key installed on link 0, armed in MANUAL (signed commands), sticks neutral."""
    v = _vehicle(**kw)
    g = ByteGCS(v, signed_codec(timestamp=TS0))
    v.advance(2.0)  # past the boot refusal
    g.setup_signing(KEY, TS0)
    assert v.signing_enabled
    g.manual()
    g.arm()
    assert v.armed
    v.read_outgoing(0)
    return v, g


def _dive(v, send, seconds=3.0, dt=0.05):
    """Advance ``seconds`` calling ``send()`` (full-down MANUAL_CONTROL) before each step; depths."""
    out = []
    for _ in range(int(round(seconds / dt))):
        if send is not None:
            send()
        v.advance(dt)
        out.append(v.depth_estimate_m())
    return np.array(out)


def test_rejected_input_has_exactly_no_effect_and_signed_input_is_obeyed():
    ref, _ = _signed_and_armed()
    depth_ref = _dive(ref, None)  # nobody touches the sticks

    v_uns, _ = _signed_and_armed()
    unsigned = ByteGCS(v_uns, Codec(255, 190))
    depth_uns = _dive(v_uns, lambda: unsigned.manual(z=0))

    v_bad, _ = _signed_and_armed()
    wrong = ByteGCS(v_bad, signed_codec(key=OTHER_KEY, timestamp=TS0 + 10**6))
    depth_bad = _dive(v_bad, lambda: wrong.manual(z=0))

    v_ok, good = _signed_and_armed()
    depth_ok = _dive(v_ok, lambda: good.manual(z=0))

    n = len(depth_ref)
    print(f"depth after 3 s full-down: no input {depth_ref[-1]:.3f} m, unsigned {depth_uns[-1]:.3f} m, "
          f"wrong key {depth_bad[-1]:.3f} m, signed {depth_ok[-1]:.3f} m (start 2.000 m)")
    # bit-for-bit the same run as no input at all: the frames were dropped before any effect
    assert_allclose(depth_uns, depth_ref, rtol=0, atol=1e-12)
    assert_allclose(depth_bad, depth_ref, rtol=0, atol=1e-12)
    assert v_uns.stats["signing_rejected_unsigned"] == n and v_uns.stats["signing_rejected_bad"] == 0
    assert v_bad.stats["signing_rejected_bad"] == n and v_bad.stats["signing_rejected_unsigned"] == 0
    # ... while the correctly signed stick moves it down by more than a metre (~0.6 m/s)
    assert depth_ok[-1] - depth_ref[-1] > 1.0
    assert v_ok.stats["signing_rejected_unsigned"] == v_ok.stats["signing_rejected_bad"] == 0


def test_every_control_message_is_rejected_unsigned():
    v, _ = _signed_and_armed()
    u = ByteGCS(v, Codec(255, 190))
    u.command(mavlink.MAV_CMD_COMPONENT_ARM_DISARM, 0)  # disarm
    u.send(mavlink.MAVLink_set_mode_message(1, 1, 0))  # STABILIZE
    u.command(mavlink.MAV_CMD_DO_SET_MODE, 1, 2)  # ALT_HOLD
    u.send(mavlink.MAVLink_param_set_message(1, 1, b"JS_GAIN_DEFAULT", 0.9, 9))
    u.send(mavlink.MAVLink_rc_channels_override_message(1, 1, *([1900] * 8), *([0] * 10)))
    u.setup_signing(bytes(32), 0)  # an unsigned "disable signing"
    assert v.armed and v.mode == 19 and v.param("JS_GAIN_DEFAULT") == 0.5 and v.channel(3) == 1500
    assert v.signing_enabled
    assert v.stats["signing_rejected_unsigned"] == 6
    assert not [m for m, _ in ByteGCS(v, Codec(255, 190)).frames() if m.get_type() == "COMMAND_ACK"]


def test_vehicle_signs_everything_it_sends_on_every_link():
    v, g = _signed_and_armed()
    extra = v.add_link()  # a link opened after the key was installed signs too
    v.advance(1.0)
    ver = Verifier(KEY, timestamp=TS0)
    for link in (0, extra):
        frames = ByteGCS(v, Codec(255, 190), link).frames()
        assert len(frames) > 20
        for _m, f in frames:
            assert independently_verifies(f, KEY)
            assert f[-13] == link  # link id = the vehicle's channel number
            assert ver.check(f) is Check.OK  # timestamps strictly increase per stream
    # the vehicle's clock runs with its time after SETUP_SIGNING (10 us units)
    ts = int.from_bytes(frames[-1][1][-12:-6], "little")
    assert TS0 + 0.9e5 <= ts <= TS0 + 1.2e5


def test_setup_signing_is_ignored_while_armed():
    v = _vehicle()
    g = ByteGCS(v, Codec(255, 190))
    v.advance(2.0)
    g.manual()
    g.arm()
    assert v.armed
    g.setup_signing(KEY)
    assert not v.signing_enabled and v.stats["signing_setup_refused"] == 1
    g.manual(z=0)  # unsigned input still works: signing never started
    assert v.channel(3) < 1500


def test_zero_key_and_zero_timestamp_disable_signing():
    v, g = _signed_and_armed()
    g.command(mavlink.MAV_CMD_COMPONENT_ARM_DISARM, 0)
    assert not v.armed
    g.setup_signing(bytes(32), 0)  # signed with the current key, so accepted
    assert not v.signing_enabled
    v.read_outgoing(0)  # the disarm's ACK went out signed, before
    v.advance(0.5)
    frames = ByteGCS(v, Codec(255, 190)).frames()
    assert frames and not any(f[2] & 1 for _m, f in frames)
    ByteGCS(v, Codec(255, 190)).arm()  # unsigned accepted again
    assert v.armed


def test_trusted_link_accepts_unsigned_other_links_do_not():
    """ArduSub's "first serial port accepts unsigned", as the constructor option."""
    v, _ = _signed_and_armed(unsigned_ok_links=(0,))
    other = v.add_link()
    ByteGCS(v, Codec(255, 190), other).manual(z=0)
    assert v.channel(3) == 1500 and v.stats["signing_rejected_unsigned"] == 1
    ByteGCS(v, Codec(255, 190), 0).manual(z=0)
    assert v.channel(3) < 1500


def test_radio_status_is_accepted_unsigned():
    v, _ = _signed_and_armed()
    before = v.stats["rx"]
    ByteGCS(v, Codec(51, 68)).send(mavlink.MAVLink_radio_status_message(200, 190, 100, 2, 3, 0, 0))
    assert v.stats["rx"] == before + 1 and v.stats["signing_rejected_unsigned"] == 0


def test_replayed_signed_command_is_rejected():
    v, g = _signed_and_armed()
    frame = g.codec.encode(mavlink.MAVLink_command_long_message(1, 1, 400, 0, 0, 0, 0, 0, 0, 0, 0))
    v.receive(frame)
    assert not v.armed
    g.arm()
    assert v.armed
    v.receive(frame)  # a recorded disarm played back
    assert v.armed and v.stats["signing_rejected_bad"] == 1
