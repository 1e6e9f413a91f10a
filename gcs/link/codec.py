"""The one MAVLink codec of the project, shared by the app (`gcs`) and the simulator (`sitl`).

pymavlink chooses the wire version per process (``MAVLINK20``) and per dialect module; its
``mavutil`` even flips a process to MAVLink 2 when it first sees a v2 frame. We never rely
on that: every encoder/decoder in the project is built here on the ardupilotmega MAVLink 2
dialect module, imported explicitly (that needs no environment variable), and the
process-wide setting that ``mavutil`` reads is made by :func:`use_mavlink2`, called once by
each entry point (``gcs``, ``python -m sitl``, the test session) and by a library function
that opens ``mavutil`` itself. Importing this module changes nothing process-wide.
"""

from __future__ import annotations

import os
import sys
from collections.abc import Iterator

from pymavlink.dialects.v20 import ardupilotmega as mavlink

__all__ = ["mavlink", "use_mavlink2", "Codec", "GCS_SYSID", "GCS_COMPID", "VEHICLE_SYSID", "VEHICLE_COMPID"]

GCS_SYSID = 255  #: ArduSub's default SYSID_MYGCS / MAV_GCS_SYSID
GCS_COMPID = 190  #: MAV_COMP_ID_MISSIONPLANNER, what QGroundControl and MAVProxy use
VEHICLE_SYSID = 1
VEHICLE_COMPID = 1


def use_mavlink2() -> None:
    """Pin this process to MAVLink 2 and the ardupilotmega dialect, for ``mavutil`` too.

    Process-wide, so called once by each entry point (``gcs``, ``python -m sitl``, the test
    session) rather than as a side effect of importing a module.
    """
    os.environ["MAVLINK20"] = "1"
    os.environ["MAVLINK_DIALECT"] = "ardupilotmega"
    mavutil = sys.modules.get("pymavlink.mavutil")
    if mavutil is not None:  # imported before us: make it agree
        mavutil.set_dialect("ardupilotmega")


class Codec:
    """Encode outgoing messages as MAVLink 2 bytes and decode incoming bytes, never raising.

    Parameters
    ----------
    sysid, compid : int
        Our identity, stamped on every frame we encode.

    Attributes
    ----------
    rx_messages : int
        Valid frames decoded.
    bad_bytes : int
        Bytes discarded as garbage (bad CRC, unknown message, truncated frame, noise).
    tx_messages : int
        Frames encoded.

    Notes
    -----
    Signing (:meth:`enable_signing`) signs what we *encode*; decoding never checks
    signatures (``decode`` returns signed and unsigned frames alike, signature block kept
    in ``msg.get_msgbuf()``): the caller checks them with :class:`gcs.link.signing.Verifier`,
    which tells unsigned, wrongly signed and replayed frames apart. That is why the parser
    is a second pymavlink object: pymavlink verifies (and drops) on the object that holds
    the key.
    """

    def __init__(self, sysid: int, compid: int) -> None:
        self.mav = mavlink.MAVLink(None, srcSystem=sysid, srcComponent=compid)
        self._rx = mavlink.MAVLink(None, srcSystem=sysid, srcComponent=compid)  # never holds a key
        self._buf = bytearray()  # bytes of a frame not complete yet
        self.rx_messages = 0
        self.bad_bytes = 0
        self.tx_messages = 0

    @property
    def sysid(self) -> int:
        return self.mav.srcSystem

    @property
    def compid(self) -> int:
        return self.mav.srcComponent

    # -- signing (MAVLink 2, see gcs.link.signing) ----------------------------------------------
    def enable_signing(self, key: bytes, link_id: int = 0, timestamp: int = 0) -> None:
        """Sign every frame encoded from now on with ``key`` (32 bytes).

        ``link_id`` (0-255) goes in each signature block; ``timestamp`` (10 us units since
        2015-01-01) is where the frames' timestamps start (pymavlink adds 1 per frame; raise
        it with :meth:`advance_signing_timestamp`).
        """
        key = bytes(key)
        if len(key) != 32:
            raise ValueError(f"a signing key is 32 bytes, got {len(key)}")
        s = self.mav.signing
        s.secret_key = key
        s.link_id = int(link_id) & 0xFF
        s.timestamp = max(int(timestamp), s.timestamp)
        s.sign_outgoing = True

    def disable_signing(self) -> None:
        """Send unsigned frames again (and forget the key)."""
        s = self.mav.signing
        s.sign_outgoing = False
        s.secret_key = None

    @property
    def signing(self) -> bool:
        """True while encoded frames are signed."""
        return bool(self.mav.signing.sign_outgoing)

    @property
    def signing_timestamp(self) -> int:
        """The timestamp the next signed frame gets (10 us units since 2015-01-01)."""
        return self.mav.signing.timestamp

    def advance_signing_timestamp(self, timestamp: int) -> None:
        """Move the signing timestamp up to ``timestamp`` (never back: receivers reject that)."""
        s = self.mav.signing
        if timestamp > s.timestamp:
            s.timestamp = int(timestamp)

    def encode(self, msg: mavlink.MAVLink_message) -> bytes:
        """Pack ``msg`` (built with ``mavlink.MAVLink_<name>_message(...)``) as one frame."""
        self.tx_messages += 1
        return bytes(msg.pack(self.mav))

    def decode(self, data: bytes) -> list[mavlink.MAVLink_message]:
        """Feed raw bytes; return the complete, valid messages they finish (:meth:`messages`, as a list)."""
        return list(self.messages(data))

    def messages(self, data: bytes) -> Iterator[mavlink.MAVLink_message]:
        """Feed raw bytes; yield the complete, valid messages they finish, each decoded as it
        is reached (the control loop acts on an ATTITUDE before the frames after it are decoded).

        Garbage is counted in :attr:`bad_bytes` and dropped; partial frames are kept for the
        next call. Frames are split here, as pymavlink's robust parser splits them (a run of
        bytes that start no frame is garbage; a frame with a bad CRC, unknown incompat flags
        or that pymavlink cannot unpack is garbage as a whole), and each is decoded by
        pymavlink's ``decode`` (CRC, signature block, payload): its ``parse_buffer`` walks
        the buffer through several Python calls per byte run, which was half the cost of a
        frame on the control loop's path. The bytes read are taken off the buffer when the
        iterator finishes or is closed; frames not reached by then stay for the next call.
        """
        buf = self._buf
        if buf:
            buf += data
        else:
            buf = bytearray(data)
        # A handler of a message yielded here may feed this codec again (a bus that hands our
        # command straight back while the step runs): that call starts a buffer of its own.
        self._buf = bytearray()
        n, i = len(buf), 0
        decode = self._rx.decode
        try:
            while i < n:
                magic = buf[i]
                if magic != _V2 and magic != _V1:  # not a frame start: garbage up to the next marker
                    j = min((k for k in (buf.find(_V2, i), buf.find(_V1, i)) if k >= 0), default=n)
                    self.bad_bytes += j - i
                    i = j
                    continue
                if n - i < 3:
                    break
                flags = buf[i + 2]
                if magic == _V2:
                    size = buf[i + 1] + _V2_OVERHEAD + (_SIGNATURE_LEN if flags & _SIGNED else 0)
                else:
                    size = buf[i + 1] + _V1_OVERHEAD
                if n - i < size:
                    break  # the rest of this frame comes with the next bytes
                frame = buf[i:i + size]
                i += size
                if magic == _V2 and flags & ~_SIGNED:
                    self.bad_bytes += size  # incompat flags we do not know: pymavlink refuses them too
                    continue
                try:
                    msg = decode(frame)
                except Exception:  # bad CRC or length (MAVError), or anything pymavlink trips on
                    self.bad_bytes += size
                    continue
                self.rx_messages += 1
                yield msg
        finally:
            rest = buf[i:]  # a frame not complete yet (or not reached)
            if self._buf:  # what a nested call left came after it
                rest += self._buf
            self._buf = rest


_V1, _V2 = mavlink.PROTOCOL_MARKER_V1, mavlink.PROTOCOL_MARKER_V2
_SIGNED = mavlink.MAVLINK_IFLAG_SIGNED
_SIGNATURE_LEN = mavlink.MAVLINK_SIGNATURE_BLOCK_LEN
_V1_OVERHEAD = mavlink.HEADER_LEN_V1 + 2  # header and CRC around the payload
_V2_OVERHEAD = mavlink.HEADER_LEN_V2 + 2
