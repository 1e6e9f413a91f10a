"""Fixtures for the ArduSub conformance tests: a vehicle and a byte-level fake GCS.

Every exchange goes through real MAVLink 2 bytes: the GCS encodes with
``Codec(255, 190)`` and decodes the vehicle's replies with a second Codec, exactly as an
app on the other end of a socket would.
"""

from __future__ import annotations

import pytest

from gcs.link.codec import Codec, mavlink
from sitl.ardusub import ArduSubVehicle
from sitl.ardusub.boot import BOOTED_S
from sitl.model import BlueROV2Sim


class FakeGCS:
    """A ground station speaking bytes to an :class:`ArduSubVehicle` on one link.

    Parameters
    ----------
    vehicle : ArduSubVehicle
    sysid, compid : int
        The identity stamped on what we send.
    link : int
        The vehicle link we talk on.
    """

    def __init__(self, vehicle: ArduSubVehicle, sysid: int = 255, compid: int = 190, link: int = 0):
        self.vehicle = vehicle
        self.tx = Codec(sysid, compid)
        self.rx = Codec(sysid, compid)
        self.link = link
        self.inbox: list = []  # every message received, in order

    # --- sending ---------------------------------------------------------------------------
    def send(self, msg) -> None:
        self.vehicle.receive(self.tx.encode(msg), self.link)

    def manual(self, x=0, y=0, z=500, r=0, buttons=0, target=1, **ext) -> None:
        self.send(mavlink.MAVLink_manual_control_message(target, x, y, z, r, buttons, **ext))

    def heartbeat(self) -> None:
        self.send(mavlink.MAVLink_heartbeat_message(mavlink.MAV_TYPE_GCS, mavlink.MAV_AUTOPILOT_INVALID,
                                                    0, 0, 0, 3))

    def rc_override(self, chans, target_system=1, target_component=1) -> None:
        """``chans``: up to 18 values (missing ones sent as 65535 'unchanged' for 1-8, 0 after)."""
        vals = list(chans) + [65535] * (8 - len(chans))
        vals = vals + [0] * (18 - len(vals))
        self.send(mavlink.MAVLink_rc_channels_override_message(target_system, target_component, *vals))

    def command(self, command: int, *params: float, target_system=1, target_component=1):
        """Send COMMAND_LONG; return the COMMAND_ACK for it (queued immediately by the vehicle)."""
        p = list(params) + [0.0] * (7 - len(params))
        self.send(mavlink.MAVLink_command_long_message(target_system, target_component, command, 0, *p))
        acks = [m for m in self.poll() if m.get_type() == "COMMAND_ACK" and m.command == command]
        return acks[-1] if acks else None

    def set_mode(self, mode: int):
        return self.command(mavlink.MAV_CMD_DO_SET_MODE, 1, mode)

    def arm(self, force: bool = False):
        return self.command(mavlink.MAV_CMD_COMPONENT_ARM_DISARM, 1, 21196 if force else 0)

    def disarm(self):
        return self.command(mavlink.MAV_CMD_COMPONENT_ARM_DISARM, 0)

    # --- receiving -------------------------------------------------------------------------
    def poll(self) -> list:
        """Drain the vehicle's queue for our link and return the messages decoded."""
        msgs = self.rx.decode(self.vehicle.read_outgoing(self.link))
        self.inbox.extend(msgs)
        return msgs

    def run(self, seconds: float, dt: float = 0.1, each=None) -> list:
        """Advance the vehicle ``seconds`` in steps of ``dt``, calling ``each()`` before every
        step (e.g. to stream MANUAL_CONTROL); return every message received meanwhile."""
        out = []
        dt = min(dt, seconds)
        n = int(round(seconds / dt))
        for _ in range(n):
            if each is not None:
                each()
            self.vehicle.advance(dt)
            out.extend(self.poll())
        return out

    @staticmethod
    def of_type(msgs, name: str) -> list:
        """The messages of type ``name`` in ``msgs``."""
        return [m for m in msgs if m.get_type() == name]

    @staticmethod
    def texts(msgs) -> list[str]:
        """STATUSTEXT texts in ``msgs``."""
        return [m.text for m in msgs if m.get_type() == "STATUSTEXT"]


@pytest.fixture
def new_gcs():
    """Factory: ``new_gcs(vehicle, sysid=255, compid=190, link=0)`` -> FakeGCS."""
    return FakeGCS


@pytest.fixture
def make_vehicle():
    """Factory: ``make_vehicle(initial_depth_m=..., params=..., **vehicle_kwargs)``.

    A vehicle whose boot is over (``boot_elapsed_s=BOOTED_S``) unless told otherwise: the
    boot has its own tests (test_ardusub_boot.py), the others test one thing at a time.
    """

    def make(initial_depth_m: float = 0.0, initial_yaw_rad: float = 0.0, seed: int = 0, **kw):
        sim = BlueROV2Sim(seed=seed, initial_depth_m=initial_depth_m, initial_yaw_rad=initial_yaw_rad)
        kw.setdefault("boot_elapsed_s", BOOTED_S)
        return ArduSubVehicle(sim, seed=seed, **kw)

    return make


@pytest.fixture
def vehicle(make_vehicle):
    """A vehicle at the surface, its boot over."""
    return make_vehicle()


@pytest.fixture
def fresh(make_vehicle):
    """(vehicle, gcs): a vehicle just powered on (boot_elapsed_s = 0), at the surface."""
    v = make_vehicle(boot_elapsed_s=0.0)
    return v, FakeGCS(v)


@pytest.fixture
def gcs(vehicle):
    return FakeGCS(vehicle)


@pytest.fixture
def armed(make_vehicle):
    """(vehicle, gcs) armed in MANUAL at 1 m depth, past the boot refusal, sticks neutral."""
    v = make_vehicle(initial_depth_m=1.0)
    g = FakeGCS(v)
    g.run(2.0)
    g.manual()
    ack = g.arm()
    assert ack is not None and ack.result == mavlink.MAV_RESULT_ACCEPTED
    return v, g
