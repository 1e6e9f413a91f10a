"""A second ground station on the app's link to the in-process simulator (real MAVLink bytes).

It plays what MAVProxy, QGroundControl or BlueOS do to stream rates: its own identity
(sysid/compid), a 1 Hz GCS heartbeat that reaches the app as a router would forward it,
and REQUEST_DATA_STREAM to the vehicle on the app's channel (where, as on ArduSub, it
overrides the app's SET_MESSAGE_INTERVALs). It runs on the session's clock, so the
lock-step dry run stays deterministic.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from gcs.link import Link
from gcs.link.codec import Codec, mavlink
from gcs.runtime.session import Session


@dataclass
class OtherStation:
    """``rate_hz``: what it asks every stream for (0 = streams off); ``every_s``: how often it
    asks again (MAVProxy: every 15 s; a tug of war: 0.1 s); ``start_s``: s after the vehicle
    is first seen armed (the mission's start) of the first request."""

    rate_hz: int
    every_s: float
    start_s: float
    sysid: int = 255
    compid: int = 230  # MAVProxy's default identity
    #: MANUAL_CONTROL (neutral sticks, as QGroundControl with its joystick on) this often (Hz)
    #: from ``start_s`` instead of stream requests; 0: none
    pilot_hz: float = 0.0
    requests: int = 0
    task: object = None
    _codec: Codec = field(init=False)
    _channel: int = 0

    def __post_init__(self) -> None:
        self._codec = Codec(self.sysid, self.compid)

    def _to_vehicle(self, vehicle, msg) -> bytes:
        frame = self._codec.encode(msg)
        vehicle.receive(frame, self._channel)  # the app's channel: what it asks affects the app's streams
        return frame

    async def run(self, session: Session, vehicle) -> None:
        """Heartbeat at 1 Hz from the start; requests from ``start_s`` after the vehicle arms."""
        clock, link = session.clock, session.link
        self._channel = link.transport.link_id  # the SimTransport's link on the simulator
        next_hb = armed_at = next_req = None
        while True:
            now = clock.now()
            if next_hb is None or now >= next_hb:
                self._heartbeat(vehicle, link)
                next_hb = now + 1.0
            if armed_at is None and session.vehicle.tm.armed:
                armed_at = now
            if armed_at is not None and now - armed_at >= self.start_s and (next_req is None or now >= next_req):
                if self.pilot_hz > 0:
                    link.feed(self._to_vehicle(vehicle, mavlink.MAVLink_manual_control_message(1, 0, 0, 500, 0, 0)))
                    next_req = now + 1.0 / self.pilot_hz
                else:
                    self._to_vehicle(vehicle, mavlink.MAVLink_request_data_stream_message(
                        1, 1, mavlink.MAV_DATA_STREAM_ALL, self.rate_hz, 1 if self.rate_hz > 0 else 0))
                    next_req = now + self.every_s
                self.requests += 1
            await clock.sleep(0.02)

    def _heartbeat(self, vehicle, link: Link) -> None:
        frame = self._to_vehicle(vehicle, mavlink.MAVLink_heartbeat_message(
            mavlink.MAV_TYPE_GCS, mavlink.MAV_AUTOPILOT_INVALID, 0, 0, mavlink.MAV_STATE_ACTIVE, 3))
        link.feed(frame)  # forwarded to the app, as ArduSub's routing or a UDP broadcast would


def with_station(monkeypatch, station: OtherStation) -> None:
    """Make every dry run of this test fly with ``station`` on its link (``gcs dry-run`` too)."""
    import asyncio

    from gcs.runtime import runner

    real = runner.sim_session

    def sim_session(*args, **kwargs):
        session, vehicle = real(*args, **kwargs)
        task = asyncio.get_running_loop().create_task(station.run(session, vehicle))
        station.task = task  # kept referenced; it ends with the run's event loop
        return session, vehicle

    monkeypatch.setattr(runner, "sim_session", sim_session)
