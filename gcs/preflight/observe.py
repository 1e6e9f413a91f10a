"""The I/O of the pre-dive check: connect, observe a few seconds, probe the rates, restore.

Changes nothing on the vehicle: no arming, no parameter writes, no GCS heartbeat (ArduSub's
GCS failsafe starts counting once it has seen one, so a check that sent one and went away
would leave an armed vehicle to trip it later). The only commands are reads
(PARAM_REQUEST_READ, MAV_CMD_GET_MESSAGE_INTERVAL, MAV_CMD_REQUEST_MESSAGE) and
MAV_CMD_SET_MESSAGE_INTERVAL for the rate probe, each message's interval read first and put
back afterwards (the default first, the exact interval if that was not it), then read again
to confirm. A message whose interval cannot be read is not probed.

Timeline (real time against ``python -m sitl`` in about 3 s): first heartbeat; read the
intervals, ask the mission's rates, read them back; :data:`WINDOW_S` of measurement on
:attr:`gcs.vehicle.Vehicle.rates` (reset when our rates took effect, so older samples at
the old rates do not dilute it) while the parameters and AUTOPILOT_VERSION are read, and
every depth source's readings over the same window (:mod:`gcs.preflight.depth`); read
the intervals again (another station may have changed them), restore, confirm.
"""

from __future__ import annotations

import asyncio
import copy
import math
from typing import Any

from gcs.errors import GcsError
from gcs.link.codec import mavlink
from gcs.preflight.checks import DepthSeries, Observation, Probe, Signing, same_interval
from gcs.preflight.signals import probe_rates
from gcs.profile import Profile
from gcs.runtime.session import Session
from gcs.vehicle import PA_PER_M_FRESH, Vehicle

__all__ = ["observe", "hardware_uid", "WINDOW_S", "PARAMS"]

#: seconds of measurement after our rates took effect; the rate is read half-way and at the end
WINDOW_S = 1.6
#: after the first heartbeat, wait this long (s) for the first telemetry: ArduSub sends only
#: heartbeats for its first ~1.75 s after power-on (sitl/ardusub/boot.py, from its tlogs)
TELEMETRY_WAIT_S = 3.0
#: how long one round of requests waits for its answers (s), and how many rounds
REPLY_S = 0.5
TRIES = 2
#: what the checks read (4.7 and 4.5 names of the GCS sysid; the barometers' ground
#: pressure so that pressure depth is the vehicle's own)
PARAMS = ("MAV_GCS_SYSID", "SYSID_MYGCS", "FS_PILOT_INPUT", "FS_PILOT_TIMEOUT", "FS_GCS_ENABLE", "FS_GCS_TIMEOUT",
          "JS_GAIN_DEFAULT", "JS_THR_GAIN", "RC_OVERRIDE_TIME", "BARO1_GND_PRESS", "BARO2_GND_PRESS")
_MAVLINK2_MAGIC = 0xFD
_IFLAG_SIGNED = 0x01


class _Listener:
    """What the vehicle facade does not keep: its heartbeat's type, AUTOPILOT_VERSION,
    MESSAGE_INTERVAL answers, and whether its frames carry a signature."""

    def __init__(self) -> None:
        self.mav_type: int | None = None
        self.autopilot: int | None = None
        self.version: int | None = None
        self.uid: str | None = None  #: AUTOPILOT_VERSION's hardware id (hex), None if it gave none
        self.intervals: dict[int, int] = {}
        self.signed_frames = 0

    def on_message(self, msg: Any, t: float) -> None:
        mtype = msg.get_type()
        buf = msg.get_msgbuf()
        if len(buf) > 2 and buf[0] == _MAVLINK2_MAGIC and buf[2] & _IFLAG_SIGNED:
            self.signed_frames += 1
        if mtype == "HEARTBEAT" and msg.type != mavlink.MAV_TYPE_GCS:
            self.mav_type, self.autopilot = msg.type, msg.autopilot
        elif mtype == "AUTOPILOT_VERSION":
            self.version = int(msg.flight_sw_version)
            self.uid = hardware_uid(msg)
        elif mtype == "MESSAGE_INTERVAL":
            self.intervals[int(msg.message_id)] = int(msg.interval_us)


def hardware_uid(msg: Any) -> str | None:
    """AUTOPILOT_VERSION's id of the flight controller as hex: uid2 (18 bytes, MAVLink 2)
    when any byte is set, else uid (64 bits) when nonzero, else None (a simulator's zeros)."""
    uid2 = bytes(int(b) & 0xFF for b in (getattr(msg, "uid2", None) or []))
    if any(uid2):
        return uid2.hex()
    uid = int(getattr(msg, "uid", 0) or 0)
    return f"{uid:016x}" if uid else None


#: the messages of the depth sources the check measures, and their mission.depth_source names
DEPTH_MESSAGES = {"SCALED_PRESSURE2": "scaled_pressure2", "SCALED_PRESSURE": "scaled_pressure",
                  "GLOBAL_POSITION_INT": "global_position_int", "LOCAL_POSITION_NED": "local_position_ned"}


class _DepthRecorder:
    """Every depth source's readings while :attr:`on`, as the vehicle facade converted them
    (it is subscribed first, so its sample of this message is there already)."""

    def __init__(self, vehicle: Vehicle) -> None:
        self.vehicle = vehicle
        self.on = False
        self.rows: dict[str, list[tuple[float, float, float]]] = {}  # source -> (t vehicle s, m, Pa or nan)

    def on_message(self, msg: Any, t: float) -> None:
        if not self.on:
            return
        source = DEPTH_MESSAGES.get(msg.get_type())
        if source is None:
            return
        s = self.vehicle.tm.depth.get(source)
        if s is None or s.t_rx != t:  # not taken (a value the facade refused)
            return
        pa = float(msg.press_abs) * 100.0 if source.startswith("scaled_pressure") else math.nan
        self.rows.setdefault(source, []).append((s.t_vehicle_s, s.value, pa))

    def series(self) -> dict[str, DepthSeries]:
        """The readings; a pressure source's depths on the surface pressure of its last one (the
        ground pressure parameters arrive during the window: before them the facade takes its
        first sample for the surface), with the facade's own Pa per metre."""
        k = PA_PER_M_FRESH * self.vehicle.spec_gravity
        out = {}
        for source, rows in self.rows.items():
            _, d_end, pa_end = rows[-1]
            depths = [d_end + (pa - pa_end) / k if math.isfinite(pa_end) else d for _, d, pa in rows]
            out[source] = DepthSeries(source, tuple(r[0] for r in rows), tuple(depths))
        return out


class _Prober:
    """The requests of one check, on one session (every wait on the session's clock)."""

    def __init__(self, session: Session) -> None:
        self.session = session
        self.link = session.link
        self.clock = session.clock
        self.vehicle = session.vehicle
        self.heard = _Listener()
        self.depths = _DepthRecorder(self.vehicle)

    def _command(self, command: int, *params: float) -> None:
        tsys, tcomp = self.link.target
        p = list(params) + [0.0] * (7 - len(params))
        self.link.send(mavlink.MAVLink_command_long_message(tsys, tcomp, command, 0, *p))

    async def until(self, done: Any, timeout_s: float) -> None:
        deadline = self.clock.now() + timeout_s
        while not done() and self.clock.now() < deadline:
            await self.clock.sleep(0.01)

    async def intervals(self, ids: list[int]) -> dict[int, int | None]:
        """MESSAGE_INTERVAL of each message (us; None: no answer), asked all at once."""
        got = self.heard.intervals
        for mid in ids:
            got.pop(mid, None)
        for _ in range(TRIES):
            for mid in ids:
                if mid not in got:
                    self._command(mavlink.MAV_CMD_GET_MESSAGE_INTERVAL, mid)
            await self.until(lambda: all(m in got for m in ids), REPLY_S)
            if all(m in got for m in ids):
                break
        return {mid: got.get(mid) for mid in ids}

    def set_intervals(self, wanted_us: dict[int, float]) -> None:
        """MAV_CMD_SET_MESSAGE_INTERVAL for each (us; -1 off, 0 the default), all at once; the
        ACKs are not awaited: the MESSAGE_INTERVAL read that follows says what took."""
        for mid, us in wanted_us.items():
            self._command(mavlink.MAV_CMD_SET_MESSAGE_INTERVAL, mid, us)

    async def params(self, names: tuple[str, ...]) -> dict[str, float]:
        """PARAM_REQUEST_READ for each name at once; an unknown name gets no answer (ArduSub)."""
        tm = self.vehicle.tm
        for n in names:
            tm.params.pop(n, None)
        tsys, tcomp = self.link.target
        for _ in range(TRIES):
            pending = [n for n in names if n not in tm.params]
            for n in pending:
                self.link.send(mavlink.MAVLink_param_request_read_message(tsys, tcomp, n.encode(), -1))
            await self.until(lambda: all(n in tm.params for n in names), REPLY_S)
        return {n: tm.params[n] for n in names if n in tm.params}

    async def version(self) -> None:
        for _ in range(TRIES):
            self._command(mavlink.MAV_CMD_REQUEST_MESSAGE, mavlink.MAVLINK_MSG_ID_AUTOPILOT_VERSION)
            await self.until(lambda: self.heard.version is not None, REPLY_S)
            if self.heard.version is not None:
                return


def _msg_id(name: str) -> int:
    return int(getattr(mavlink, f"MAVLINK_MSG_ID_{name}"))


async def _probe(pr: _Prober, rates: dict[str, float], window_s: float,
                 meanwhile: list[Any]) -> dict[str, Probe]:
    """Read, ask, measure (running ``meanwhile``), read again, restore, confirm."""
    ids = {name: _msg_id(name) for name in rates}
    before = await pr.intervals(list(ids.values()))
    probed = {name: mid for name, mid in ids.items() if before[mid] is not None}  # restorable only
    pr.set_intervals({mid: 1e6 / rates[name] for name, mid in probed.items()})
    took = await pr.intervals(list(probed.values()))
    meter, clock = pr.vehicle.rates, pr.clock
    meter.reset()  # samples at the old rates would dilute the window
    pr.depths.on = True  # the depth sources over the same window
    t0 = clock.now()
    work = [asyncio.ensure_future(c) for c in meanwhile]
    await clock.sleep(window_s / 2)
    half = meter.rates(clock.now())
    await clock.sleep(max(0.0, t0 + window_s - clock.now()))
    end = meter.rates(clock.now())
    pr.depths.on = False
    for task in work:
        await task
    at_end = await pr.intervals(list(probed.values()))
    # the default first: if that was the state before, nothing of ours is left behind
    pr.set_intervals(dict.fromkeys(probed.values(), 0.0))
    restored = await pr.intervals(list(probed.values()))
    exact = {mid: float(before[mid] or 0) for mid in probed.values() if not same_interval(restored[mid], before[mid])}
    if exact:
        pr.set_intervals(exact)
        restored.update(await pr.intervals(list(exact)))
    out = {}
    for name, mid in ids.items():
        out[name] = Probe(name=name, asked_hz=rates[name], before_us=before[mid], probe_us=took.get(mid),
                          rate_hz=max(half.get(name, 0.0), end.get(name, 0.0)), rate_end_hz=end.get(name, 0.0),
                          end_us=at_end.get(mid), restored_us=restored.get(mid))
    return out


async def observe(session: Session, profile: Profile, *, heartbeat_timeout_s: float | None = None,
                  window_s: float = WINDOW_S) -> Observation:
    """Connect (open the link, wait for the vehicle's heartbeat) and observe it for the checks.

    Never raises for what the link or the vehicle does: a link that cannot be opened or a
    vehicle that is not heard is :attr:`Observation.error`.
    """
    link, clock, v = session.link, session.clock, session.vehicle
    t0 = clock.now()
    obs = Observation(link=link.transport.description, our_sysid=link.sysid)
    pr = _Prober(session)
    unsubscribe = link.subscribe(pr.heard.on_message)
    unsubscribe_depths = link.subscribe(pr.depths.on_message)
    timeout = profile.connection.heartbeat_timeout_s if heartbeat_timeout_s is None else heartbeat_timeout_s
    try:
        try:
            await session.open()
            await v.wait_heartbeat(timeout)
        except (GcsError, OSError) as exc:
            obs.error = str(exc)
            obs.stations = link.stations.all()
            obs.vehicle_type, obs.autopilot = pr.heard.mav_type, pr.heard.autopilot
            return obs
        obs.heard_vehicle = True
        await pr.until(lambda: v.tm.vehicle_boot_s is not None, TELEMETRY_WAIT_S)
        obs.vehicle_sysid, obs.vehicle_compid = link.vehicle_sysid, link.vehicle_compid
        params: dict[str, float] = {}

        async def read_params() -> None:
            params.update(await pr.params(PARAMS))

        obs.probes = await _probe(pr, probe_rates(profile), window_s, [read_params(), pr.version()])
        obs.params = params
        obs.depth_series = pr.depths.series()
        obs.vehicle_type, obs.autopilot = pr.heard.mav_type, pr.heard.autopilot
        obs.flight_sw_version = pr.heard.version
        obs.hardware_uid = pr.heard.uid
        obs.stations = link.stations.active(clock.now())
        obs.other_pilots = {k: v for k, v in link.other_pilots.items() if v[1] >= t0}
        obs.signing = Signing(we_sign=link.signing, vehicle_frames_signed=pr.heard.signed_frames > 0,
                              vehicle_signs_our_key=link.vehicle_signs, bad_signature=link.stats.bad_signature)
        obs.reboot_rx_s = v.reboot_times[-1] if v.reboot_times else obs.reboot_rx_s
        obs.tm = copy.deepcopy(v.tm)  # what was seen, not what comes later
        return obs
    finally:
        unsubscribe()
        unsubscribe_depths()
        obs.duration_s = clock.now() - t0
