"""The app's Link: signing policy on input, signed output, tlog hygiene, sysid filter, other GCS."""

from __future__ import annotations

import io

from gcs.clock import WallClock
from gcs.link import Link, TlogWriter
from gcs.link.codec import Codec, mavlink
from gcs.link.signing import signing_timestamp

from .conftest import KEY, OTHER_KEY, independently_verifies, signed_codec, split_frames


class Sink:
    description = "sink"

    def __init__(self):
        self.data = bytearray()

    def write(self, data):
        self.data += data


def _hb(mav_type=mavlink.MAV_TYPE_SUBMARINE):
    return mavlink.MAVLink_heartbeat_message(mav_type, 3, 81, 19, 3, 3)


def _att():
    return mavlink.MAVLink_attitude_message(10, 0.1, 0.2, 0.3, 0, 0, 0)


def _link(**kw):
    link = Link(Sink(), WallClock(), **kw)
    got = []
    link.subscribe(lambda m, t: got.append(m.get_type()))
    return link, got


def test_everything_sent_is_signed_and_stamped_with_the_current_time():
    link, _ = _link()
    link.enable_signing(KEY, link_id=3)
    now = signing_timestamp(link.clock.wall_epoch_s() + link.clock.now())
    for _ in range(5):
        link.send(mavlink.MAVLink_manual_control_message(1, 0, 0, 500, 0, 0))
    frames = [f for _m, f in split_frames(bytes(link.transport.data))]
    assert len(frames) == 5
    stamps = [int.from_bytes(f[-12:-6], "little") for f in frames]
    assert all(independently_verifies(f, KEY) and f[-13] == 3 for f in frames)
    assert stamps == sorted(set(stamps))  # strictly increasing
    assert now <= stamps[0] <= now + 100_000 * 5  # within seconds of now, 10 us units


def test_unsigned_vehicle_is_accepted_until_it_signs_then_unsigned_is_dropped():
    link, got = _link()
    link.enable_signing(KEY)
    veh_plain = Codec(1, 1)
    ts = signing_timestamp(link.clock.wall_epoch_s())
    veh_signed = signed_codec(1, 1, timestamp=ts)
    link.feed(veh_plain.encode(_hb()))  # a vehicle without the key yet: accepted
    link.feed(veh_plain.encode(_att()))
    assert got == ["HEARTBEAT", "ATTITUDE"] and not link.vehicle_signs
    link.feed(veh_signed.encode(_att()))
    assert link.vehicle_signs and link.stats.signed_ok == 1
    link.feed(veh_plain.encode(_att()))  # now an unsigned "vehicle" frame is a forgery
    assert got == ["HEARTBEAT", "ATTITUDE", "ATTITUDE"]
    assert link.stats.unsigned_rejected == 1


def test_wrongly_signed_and_replayed_frames_are_always_dropped():
    link, got = _link()
    link.enable_signing(KEY)
    ts = signing_timestamp(link.clock.wall_epoch_s())
    wrong = signed_codec(1, 1, key=OTHER_KEY, timestamp=ts)
    link.feed(wrong.encode(_hb()))  # a wrongly signed heartbeat does not even identify the vehicle
    assert link.vehicle_sysid is None and got == []
    good = signed_codec(1, 1, timestamp=ts)
    f = good.encode(_hb())
    link.feed(f)
    link.feed(f)  # replayed
    assert got == ["HEARTBEAT"] and link.stats.bad_signature == 2


def test_strict_mode_drops_unsigned_from_the_start():
    link, got = _link()
    link.enable_signing(KEY, accept_unsigned=False)
    link.feed(Codec(1, 1).encode(_hb()))
    assert got == [] and link.stats.unsigned_rejected == 1


def test_setup_signing_never_reaches_the_tlog():
    fh = io.BytesIO()
    link, _ = _link()
    link.tlog = TlogWriter(fh, link.clock)
    link.send(mavlink.MAVLink_setup_signing_message(1, 1, list(KEY), 5))
    link.feed(Codec(255, 191).encode(mavlink.MAVLink_setup_signing_message(1, 1, list(KEY), 5)))
    link.send(_hb(mavlink.MAV_TYPE_GCS))
    assert KEY not in fh.getvalue()
    assert len(fh.getvalue()) > 8  # the heartbeat is there
    assert KEY in bytes(link.transport.data)  # ...while SETUP_SIGNING itself was sent


def test_only_the_vehicle_sysid_is_listened_to():
    link, got = _link(vehicle_sysid=1)
    link.feed(Codec(2, 1).encode(_hb()))  # another submarine
    link.feed(Codec(2, 1).encode(_att()))
    link.feed(Codec(1, 1).encode(_att()))
    assert got == ["ATTITUDE"] and link.stats.foreign == 2 and link.target == (1, 1)


def test_our_own_echoed_frames_are_not_another_gcs():
    link, _ = _link()
    seen = []
    link.on_other_gcs = lambda s, c: seen.append((s, c))
    link.feed(Codec(1, 1).encode(_hb()))
    for z in (500, 600, 700):
        link.feed(link.send(mavlink.MAVLink_manual_control_message(1, 0, 0, z, 0, 0)))  # a router echoes it
    assert seen == [] and link.stats.other_gcs == {}


def test_a_second_gcs_with_our_own_identity_is_detected_once():
    """QGroundControl at 255/190 (the same ids as ours) sending its own MANUAL_CONTROL."""
    link, _ = _link()
    seen = []
    link.on_other_gcs = lambda s, c: seen.append((s, c))
    link.feed(Codec(1, 1).encode(_hb()))
    qgc = Codec(255, 190)
    for _ in range(10):
        link.send(mavlink.MAVLink_manual_control_message(1, 0, 0, 500, 0, 0))
        link.feed(qgc.encode(mavlink.MAVLink_manual_control_message(1, 0, 0, 800, 0, 0)))
    link.feed(Codec(254, 1).encode(mavlink.MAVLink_rc_channels_override_message(1, 1, *([1500] * 8), *([0] * 10))))
    assert seen == [(255, 190), (254, 1)]
    assert set(link.stats.other_gcs) == {255, 254}


def test_other_gcs_is_reported_even_when_signing_drops_its_frames():
    link, _ = _link()
    link.enable_signing(KEY)
    seen = []
    link.on_other_gcs = lambda s, c: seen.append((s, c))
    link.feed(Codec(255, 190).encode(mavlink.MAVLink_manual_control_message(1, 0, 0, 800, 0, 0)))
    assert seen == [(255, 190)]


def test_a_flood_of_forged_gcs_ids_is_counted_but_reported_only_a_few_times():
    link, _ = _link()
    seen = []
    link.on_other_gcs = lambda s, c: seen.append((s, c))
    for sysid in range(2, 202):
        link.feed(Codec(sysid, 190).encode(mavlink.MAVLink_manual_control_message(1, 0, 0, 800, 0, 0)))
    assert len(link.stats.other_gcs) == 200
    assert seen == [(s, 190) for s in range(2, 10)]
