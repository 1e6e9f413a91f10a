"""Outputs: the MANUAL_CONTROL fields put ArduSub's channels where the axis command asks.

The expected channel values come from ArduSub's own conversion (joystick.cpp), written
here independently of gcs.output: ch3 = 1500 + 0.8 g (z - 500), ch4..6 = 1500 + 0.4 g v,
ch1 = 1500 + s, ch2 = 1500 + t.
"""

import pytest

from gcs.clock import WallClock
from gcs.link import Link
from gcs.link.codec import Codec
from gcs.output import ManualControlOutput, RcOverrideOutput

from .conftest import Sink


def _link():
    sink = Sink()
    return Link(sink, WallClock()), sink


def _decode(frames):
    c = Codec(1, 1)
    out = []
    for f in frames:
        out += c.decode(f)
    return out


def ardusub_channels(msg, gain, thr_gain=1.0):
    def clamp(v):
        return max(1100, min(1900, v))

    return {
        "pitch": clamp(1500 + msg.s),
        "roll": clamp(1500 + msg.t),
        "throttle": clamp(1500 + 0.8 * gain * thr_gain * (msg.z - 500)),
        "yaw": clamp(1500 + 0.4 * gain * msg.r),
        "forward": clamp(1500 + 0.4 * gain * msg.x),
        "lateral": clamp(1500 + 0.4 * gain * msg.y),
    }


@pytest.mark.parametrize("gain", [0.25, 0.5, 1.0])
@pytest.mark.parametrize(
    "axes",
    [
        (0, 0, 0, 0, 0, 0),
        (0.3, 0, -0.5, 0.75, 0.2, -0.1),
        (-1, 0, 1, -1, 1, -1),
        (0.01, 0, 0.02, -0.03, 0, 0),
    ],
)
def test_manual_control_compensates_pilot_gain(gain, axes):
    link, sink = _link()
    out = ManualControlOutput(link, lambda: gain)
    out.send(axes)
    (msg,) = _decode(sink.frames)
    assert msg.get_type() == "MANUAL_CONTROL"
    assert msg.get_srcSystem() == 255
    ch = ardusub_channels(msg, gain)
    roll, pitch, yaw, thr, fwd, lat = axes
    named = [("roll", roll), ("pitch", pitch), ("yaw", yaw), ("throttle", thr), ("forward", fwd), ("lateral", lat)]
    for name, a in named:
        # ints on the wire: within the rounding of one field unit times its gain
        assert ch[name] == pytest.approx(1500 + 400 * a, abs=1.0), name


def test_manual_control_neutral_is_500_and_clamps_non_finite():
    link, sink = _link()
    out = ManualControlOutput(link, lambda: 0.5)
    out.send((float("nan"), 0, float("inf"), 0, 0, 0))
    (msg,) = _decode(sink.frames)
    assert (msg.x, msg.y, msg.z, msg.r, msg.s, msg.t) == (0, 0, 500, 0, 0, 0)
    assert out.status.saturated


def test_rc_override_channels_and_release():
    link, sink = _link()
    out = RcOverrideOutput(link)
    out.send((0.5, 0.0, -0.25, 1.0, 0.05, 0.0))
    out.release()
    m1, m2 = _decode(sink.frames)
    assert m1.get_type() == "RC_CHANNELS_OVERRIDE"
    assert (m1.chan1_raw, m1.chan2_raw, m1.chan3_raw, m1.chan4_raw) == (1500, 1700, 1900, 1400)
    # 0.05 -> 20 us: MANUAL reads channels without a dead zone, so it is sent as is
    assert m1.chan5_raw == 1520 and m1.chan6_raw == 1500
    assert m1.chan7_raw == 65535 and m1.chan8_raw == 65535
    assert [getattr(m2, f"chan{i}_raw") for i in range(1, 9)] == [0] * 8
    assert out.status.saturated  # yaw at 1.0
