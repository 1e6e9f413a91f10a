"""ArduSub's MAVLink 2 signing, vehicle side, for :class:`sitl.ardusub.ArduSubVehicle`.

What ArduPilot does (libraries/GCS_MAVLink/GCS_Signing.cpp, and the project's ArduSub
notes): SETUP_SIGNING, taken only while disarmed, stores one key for the whole vehicle and
turns signing on for **every** link at once; each link signs what it sends with its own
link id (the channel number) and rejects every incoming frame that is not signed with the
key and newer than the last one of its stream — except RADIO_STATUS / RADIO (radio modems
cannot sign), and except on the first serial port (channel 0), where unsigned and wrongly
signed input is always accepted because that port is assumed to be a trusted USB cable.
An all-zero key with a zero timestamp turns signing off.

The simulator's links are not serial ports, so the "trusted link" exception is an option
(``unsigned_ok_links``) that defaults to none; a TCP server imitating a real vehicle's USB
port can pass ``(0,)``.

The signing clock: a vehicle without GPS has no wall time, so its timestamp starts at
SETUP_SIGNING's ``initial_timestamp`` and runs with the vehicle's own time from then on
(10 us units), and, as the specification asks, it jumps up to any newer timestamp it
accepts from a ground station.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

from gcs.link.codec import Codec, mavlink
from gcs.link.signing import TIMESTAMP_UNITS_PER_S, Check, Verifier

__all__ = ["VehicleKey", "LinkSigning", "ALWAYS_ACCEPTED"]

#: Messages ArduPilot accepts unsigned on a signed link (from radio modems).
ALWAYS_ACCEPTED = frozenset({mavlink.MAVLINK_MSG_ID_RADIO_STATUS, mavlink.MAVLINK_MSG_ID_RADIO})


@dataclass(repr=False)
class VehicleKey:
    """The vehicle-wide key and stream table shared by every link (ArduPilot keeps one).

    Parameters
    ----------
    key : bytes
        32-byte secret.
    initial_timestamp : int
        SETUP_SIGNING's timestamp (10 us units since 2015-01-01).
    set_at_s : float
        Vehicle time when it was installed (s since boot).
    """

    key: bytes
    initial_timestamp: int
    set_at_s: float
    verifier: Verifier = field(init=False)

    def __post_init__(self) -> None:
        self.verifier = Verifier(self.key, timestamp=self.initial_timestamp)

    def __repr__(self) -> str:
        return f"VehicleKey(key=<hidden>, initial_timestamp={self.initial_timestamp}, set_at_s={self.set_at_s})"

    def timestamp_at(self, time_s: float) -> int:
        """The vehicle's signing time at ``time_s`` (s since boot): the initial timestamp
        plus the time since, or the newest timestamp accepted from a GCS if that is later."""
        running = self.initial_timestamp + int(max(0.0, time_s - self.set_at_s) * TIMESTAMP_UNITS_PER_S)
        return max(running, self.verifier.timestamp)


class LinkSigning:
    """Signing on one vehicle link: what ``ArduSubVehicle.receive`` asks about each frame.

    Parameters
    ----------
    vkey : VehicleKey
    codec : Codec
        The link's codec; its outgoing frames are signed with ``link_id``.
    link_id : int
    accept_unsigned : bool
        The trusted-port exception (ArduPilot's channel 0): accept unsigned and wrongly
        signed frames too.
    stats : dict of str to int
        The vehicle's counters: ``signing_rejected_unsigned``, ``signing_rejected_bad``
        (wrong key, altered, replayed, stale) are incremented here.
    """

    def __init__(self, vkey: VehicleKey, codec: Codec, link_id: int, accept_unsigned: bool,
                 stats: dict[str, int]) -> None:
        self.vkey = vkey
        self.codec = codec
        self.link_id = link_id
        self.accept_unsigned = accept_unsigned
        self.stats = stats
        codec.enable_signing(vkey.key, link_id, vkey.initial_timestamp)

    def __repr__(self) -> str:
        return f"LinkSigning(link_id={self.link_id}, accept_unsigned={self.accept_unsigned})"

    def accept(self, msg: Any) -> bool:
        """Whether the vehicle acts on ``msg`` (a decoded message with its frame bytes)."""
        result = self.vkey.verifier.check(bytes(msg.get_msgbuf()))
        if result is Check.OK or self.accept_unsigned or msg.get_msgId() in ALWAYS_ACCEPTED:
            return True
        self.stats["signing_rejected_unsigned" if result is Check.UNSIGNED else "signing_rejected_bad"] += 1
        return False

    def before_send(self, time_s: float) -> None:
        """Bring the outgoing timestamp up to the vehicle's signing time (s since boot)."""
        self.codec.advance_signing_timestamp(self.vkey.timestamp_at(time_s))

    def stop(self) -> None:
        self.codec.disable_signing()
