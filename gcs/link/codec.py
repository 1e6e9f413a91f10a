"""The one MAVLink codec of the project, shared by the app (`gcs`) and the simulator (`sitl`).

pymavlink chooses the wire version per process (``MAVLINK20``) and per dialect module; its
``mavutil`` even flips a process to MAVLink 2 when it first sees a v2 frame. We never rely
on that: this module pins the ardupilotmega dialect and MAVLink 2 once, explicitly, before
anything imports ``mavutil``, and every encoder/decoder in the project is built here.
"""

from __future__ import annotations

import os

# Set once, before any pymavlink import elsewhere, so mavutil (used to read tlogs) agrees.
os.environ["MAVLINK20"] = "1"
os.environ.setdefault("MAVLINK_DIALECT", "ardupilotmega")

from pymavlink.dialects.v20 import ardupilotmega as mavlink  # noqa: E402

__all__ = ["mavlink", "Codec", "GCS_SYSID", "GCS_COMPID", "VEHICLE_SYSID", "VEHICLE_COMPID"]

GCS_SYSID = 255  #: ArduSub's default SYSID_MYGCS / MAV_GCS_SYSID
GCS_COMPID = 190  #: MAV_COMP_ID_MISSIONPLANNER, what QGroundControl and MAVProxy use
VEHICLE_SYSID = 1
VEHICLE_COMPID = 1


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
    """

    def __init__(self, sysid: int, compid: int) -> None:
        self.mav = mavlink.MAVLink(None, srcSystem=sysid, srcComponent=compid)
        self.mav.robust_parsing = True
        self.rx_messages = 0
        self.bad_bytes = 0
        self.tx_messages = 0

    @property
    def sysid(self) -> int:
        return self.mav.srcSystem

    @property
    def compid(self) -> int:
        return self.mav.srcComponent

    def encode(self, msg: mavlink.MAVLink_message) -> bytes:
        """Pack ``msg`` (built with ``mavlink.MAVLink_<name>_message(...)``) as one frame."""
        self.tx_messages += 1
        return bytes(msg.pack(self.mav))

    def decode(self, data: bytes) -> list[mavlink.MAVLink_message]:
        """Feed raw bytes; return the complete, valid messages they finish.

        Garbage is counted in :attr:`bad_bytes` and dropped; partial frames are kept for the
        next call.
        """
        out: list[mavlink.MAVLink_message] = []
        try:
            msgs = self.mav.parse_buffer(data) or []
        except Exception:  # pymavlink can raise on pathological input; never let it out
            self.bad_bytes += len(data)
            self.mav.buf = bytearray()
            self.mav.buf_index = 0
            return out
        for m in msgs:
            if isinstance(m, mavlink.MAVLink_bad_data):
                self.bad_bytes += len(m.data)
            else:
                out.append(m)
        self.rx_messages += len(out)
        return out
