"""The Link: identity learning, foreign traffic, garbage, tlog readable by mavutil."""

import random
from pathlib import Path

import pytest

from gcs.clock import WallClock
from gcs.link import Link, TlogWriter, parse_url
from gcs.link.codec import Codec, mavlink
from gcs.link.transport import LinkError, TcpTransport, UdpTransport

from .conftest import Sink


def hb(codec, mav_type=mavlink.MAV_TYPE_SUBMARINE):
    return codec.encode(mavlink.MAVLink_heartbeat_message(mav_type, 3, 81, 19, 3, 3))


def test_learns_vehicle_from_submarine_heartbeat_and_ignores_others(tmp_path):
    link = Link(Sink(), WallClock())
    got = []
    link.subscribe(lambda m, t: got.append(m.get_type()))
    veh, other, qgc = Codec(1, 1), Codec(7, 1), Codec(254, 190)
    link.feed(other.encode(mavlink.MAVLink_attitude_message(0, 0, 0, 0, 0, 0, 0)))
    link.feed(hb(veh))
    assert link.vehicle_sysid == 1 and link.target == (1, 1)
    link.feed(hb(other))
    link.feed(qgc.encode(mavlink.MAVLink_manual_control_message(1, 0, 0, 500, 0, 0)))
    link.feed(veh.encode(mavlink.MAVLink_attitude_message(10, 0.1, 0.2, 0.3, 0, 0, 0)))
    assert got == ["HEARTBEAT", "ATTITUDE"]
    # the attitude from sysid 7 came before any vehicle was known; the rest are foreign
    assert link.stats.before_vehicle == 1 and link.stats.foreign == 2
    assert 254 in link.stats.other_gcs


def test_garbage_is_counted_not_raised():
    link = Link(Sink(), WallClock())
    veh = Codec(1, 1)
    rng = random.Random(1)
    junk = bytes(rng.randrange(256) for _ in range(20000)).replace(b"\xfd", b"\x00").replace(b"\xfe", b"\x00")
    link.feed(junk + hb(veh))
    assert link.stats.bad_bytes == len(junk)
    assert link.vehicle_sysid == 1


def test_tlog_is_readable_by_mavutil(tmp_path):
    from pymavlink import mavutil

    path = tmp_path / "x.tlog"
    clock = WallClock()
    with open(path, "wb") as fh:
        link = Link(Sink(), clock)
        link.tlog = TlogWriter(fh, clock)
        link.feed(hb(Codec(1, 1)))
        link.send(mavlink.MAVLink_manual_control_message(1, 0, 0, 700, 0, 0))
    m = mavutil.mavlink_connection(str(path))
    types = []
    while (msg := m.recv_match()) is not None:
        types.append((msg.get_type(), msg.get_srcSystem()))
    assert types == [("HEARTBEAT", 1), ("MANUAL_CONTROL", 255)]


def test_parse_url():
    assert isinstance(parse_url("tcp:127.0.0.1:5760"), TcpTransport)
    u = parse_url("udpin:0.0.0.0:14550")
    assert isinstance(u, UdpTransport) and u.listen and u.port == 14550
    assert not parse_url("udpout:127.0.0.1:14550").listen
    for bad in ["tcp:5760", "udp:host:notaport", "bogus", "tcp:h:70000"]:
        with pytest.raises(LinkError):
            parse_url(bad)


def test_parse_url_uses_the_endpoint_parser_and_its_messages():
    from gcs.link.endpoint import parse_endpoint
    from gcs.link.transport import SerialTransport

    s = parse_url("serial:/dev/ttyACM0:57600")
    assert isinstance(s, SerialTransport) and (s.path, s.baud) == ("/dev/ttyACM0", 57600)
    assert parse_url("/dev/ttyUSB0").baud == 115200
    for bad in ["udp:0.0.0.0:14550", "tcp:h:0", "udpin:h:x", " tcp:h:1", "serial:"]:
        with pytest.raises(ValueError) as want:
            parse_endpoint(bad)
        with pytest.raises(LinkError) as got:
            parse_url(bad)
        assert str(got.value) == str(want.value)
    with pytest.raises(LinkError, match="say udpin: or udpout:"):
        parse_url("udp:0.0.0.0:14550")  # mavutil's udp: is ambiguous; the profile refuses it too
    with pytest.raises(LinkError, match="in-process simulator"):
        parse_url("sitl")


def _clean_env():
    import os

    env = {k: v for k, v in os.environ.items() if k not in ("MAVLINK20", "MAVLINK_DIALECT")}
    env["PYTHONPATH"] = str(Path(__file__).resolve().parents[2])
    return env


def test_importing_the_link_layer_changes_nothing_process_wide():
    import subprocess
    import sys

    code = ("import os; import gcs.link, gcs.link.codec, gcs.link.faults, gcs.link.signing; "
            "print(os.environ.get('MAVLINK20'), os.environ.get('MAVLINK_DIALECT'))")
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=_clean_env(), timeout=60)
    assert r.returncode == 0, r.stderr
    assert r.stdout.split() == ["None", "None"]


def test_the_gcs_entry_point_pins_mavlink2_once():
    import subprocess
    import sys

    code = ("import os, sys; from pymavlink import mavutil; from gcs.cli import main; rc = main(['--version']); "
            "print(os.environ.get('MAVLINK20'), os.environ.get('MAVLINK_DIALECT'), mavutil.mavlink20(), "
            "mavutil.mavlink.WIRE_PROTOCOL_VERSION)")
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=_clean_env(), timeout=60)
    assert r.returncode == 0, r.stderr
    assert r.stdout.split()[-4:] == ["1", "ardupilotmega", "True", "2.0"]


def test_codec_decodes_each_frame_as_it_is_reached():
    """The link acts on a message before the frames after it are decoded (the control step runs
    in the ATTITUDE's handler); frames not reached when the iterator is closed stay for the next call."""
    veh = Codec(1, 1)
    att = veh.encode(mavlink.MAVLink_attitude_message(5, 0.1, 0.2, 0.3, 0, 0, 0))
    press = veh.encode(mavlink.MAVLink_scaled_pressure2_message(5, 1013.0, 0.0, 2000, 0))
    ours = Codec(255, 190)
    it = ours.messages(b"junk" + att + press + hb(veh)[:5])
    assert next(it).get_type() == "ATTITUDE"
    assert ours.rx_messages == 1 and ours.bad_bytes == 4  # the pressure frame not decoded yet
    it.close()
    # the pressure frame and the partial heartbeat were kept; the heartbeat completes
    assert [m.get_type() for m in ours.decode(hb(veh)[5:])] == ["SCALED_PRESSURE2", "HEARTBEAT"]
    assert ours.rx_messages == 3 and ours.bad_bytes == 4


def test_codec_splits_frames_as_pymavlinks_robust_parser():
    """The codec's own frame splitter keeps what pymavlink's parse_buffer keeps and counts the
    bytes it discards, on chunked streams of v2, v1, signed, unknown-id, bit-flipped frames and noise."""
    rng = random.Random(7)
    veh = Codec(1, 1)
    signer = Codec(1, 1)
    signer.enable_signing(bytes(range(32)), 1, 10**9)
    v1 = mavlink.MAVLink(None, 1, 1)
    v1.WIRE_PROTOCOL_VERSION = "1.0"
    makers = [
        lambda i: veh.encode(mavlink.MAVLink_attitude_message(i, 0.1, 0.2, 0.3, 0, 0, 0)),
        lambda i: veh.encode(mavlink.MAVLink_statustext_message(6, b"hello %d" % i)),
        lambda i: signer.encode(mavlink.MAVLink_heartbeat_message(12, 3, 81, 19, 3, 3)),
        lambda i: bytes(mavlink.MAVLink_heartbeat_message(12, 3, 81, 19, 3, 3).pack(v1, force_mavlink1=True)),
    ]
    for trial in range(200):
        data = bytearray()
        for k in range(25):
            r = rng.random()
            frame = bytearray(makers[k % len(makers)](k))
            if r < 0.6:
                data += frame
            elif r < 0.75:
                data += bytes(rng.randrange(256) for _ in range(rng.randrange(1, 40)))
            elif r < 0.9:
                frame[rng.randrange(len(frame))] ^= 1 << rng.randrange(8)  # bad CRC, length, id or flags
                data += frame
            else:
                frame[7] = 0xEE  # a message id the dialect does not know: kept, as pymavlink keeps it
                data += frame
        ours, ref = Codec(255, 190), mavlink.MAVLink(None, 255, 190)
        ref.robust_parsing = True
        got, want, want_bad, pos = [], [], 0, 0
        while pos < len(data):
            chunk = bytes(data[pos:pos + rng.randrange(1, 80)])
            pos += len(chunk)
            got += [bytes(m.get_msgbuf()) for m in ours.decode(chunk)]
            for m in ref.parse_buffer(chunk) or []:
                if isinstance(m, mavlink.MAVLink_bad_data):
                    want_bad += len(m.data)
                else:
                    want.append(bytes(m.get_msgbuf()))
        assert got == want, trial
        assert ours.bad_bytes == want_bad, trial
        assert ours.rx_messages == len(want) > 0
