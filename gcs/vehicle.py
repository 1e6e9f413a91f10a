"""The vehicle facade: telemetry state and commands with ACKs, over a :class:`~gcs.link.Link`.

The messages become typed telemetry in :mod:`gcs.decode` (the newest sample of each
quantity with its vehicle timestamp and local receive time, so the supervisor can judge its
age; reboots; ACKs). Here: the commands, ``async``, each returning a result or raising
:class:`VehicleError` with a sentence an operator can act on, and every wait for an answer
on one rule (:meth:`Vehicle.until`).
"""

from __future__ import annotations

import asyncio
import math
from collections.abc import Callable
from typing import Any

from gcs.clock import Clock
from gcs.decode import DEPTH_SOURCES, MODE_NAMES, MODES, PA_PER_M_FRESH, Decoder, Telemetry
from gcs.errors import VehicleError
from gcs.events import Event
from gcs.link import Link
from gcs.link.codec import mavlink
from gcs.link.rates import RateMeter
from gcs.link.signing import KEY_LEN, signing_timestamp
from gcs.samples import EKF_READY_FLAGS, Attitude, Battery, EkfStatus, Heartbeat, Imu, PositionNED, Sample, SysHealth

__all__ = ["Vehicle", "VehicleError", "Telemetry", "Sample", "Heartbeat", "Attitude", "PositionNED", "Battery",
           "Imu", "EkfStatus", "SysHealth", "EKF_READY_FLAGS", "MODES", "MODE_NAMES", "DEPTH_SOURCES",
           "PA_PER_M_FRESH"]

#: MAV_CMD_COMPONENT_ARM_DISARM's param2 that forces it past the pre-arm checks (MAVLink common.xml)
FORCE = 21196

RESULT_NAMES = {
    mavlink.MAV_RESULT_ACCEPTED: "ACCEPTED",
    mavlink.MAV_RESULT_TEMPORARILY_REJECTED: "TEMPORARILY_REJECTED",
    mavlink.MAV_RESULT_DENIED: "DENIED",
    mavlink.MAV_RESULT_UNSUPPORTED: "UNSUPPORTED",
    mavlink.MAV_RESULT_FAILED: "FAILED",
    mavlink.MAV_RESULT_IN_PROGRESS: "IN_PROGRESS",
}


class Vehicle:
    """Commands and telemetry of one ArduSub vehicle.

    Parameters
    ----------
    link : Link
    clock : Clock
        Every wait (an ACK, a PARAM_VALUE, a state in HEARTBEAT) is :meth:`until`: a future
        resolved when a message from the vehicle makes its condition true, raced against a
        ``clock.sleep`` of its timeout, so the same code waits in real time and in the
        lock-step dry run, and nothing polls.
    spec_gravity : float
        Water specific gravity for pressure → depth when the vehicle's BARO_SPEC_GRAV is not
        read (1.0 fresh water, ~1.025 sea water).
    """

    def __init__(self, link: Link, clock: Clock, spec_gravity: float = 1.0) -> None:
        self.link = link
        self.clock = clock
        self.decoder = Decoder(spec_gravity)
        d = self.decoder
        self.tm: Telemetry = d.tm
        self.surface_pa: dict[str, float] = d.surface_pa  #: (the decoder's: the app's surface zero)
        self.rates: RateMeter = d.rates
        self.on_statustext: Event[[float, int, str]] = d.on_statustext
        self.on_attitude: Event[[float]] = d.on_attitude
        self._acks = d.acks
        #: message name -> (Hz, clock s) of each SET_MESSAGE_INTERVAL the vehicle accepted
        self.requested: dict[str, tuple[float, float]] = {}
        self._waits: list[tuple[Callable[[], object], asyncio.Future[bool]]] = []  # until()'s
        link.subscribe(self._on_message)

    def _on_message(self, msg: Any, t: float) -> None:
        self.decoder.decode(msg, t)
        if self._waits:
            self._resolve_waits()

    def _resolve_waits(self) -> None:
        woke = False
        for cond, fut in self._waits:
            if not fut.done() and cond():
                fut.set_result(True)
                woke = True
        if woke:
            self.clock.wake()  # a lock-step clock lets the waiter run before time moves on

    async def until(self, cond: Callable[[], object], timeout_s: float) -> bool:
        """True as soon as ``cond()`` holds, checked now and after each message from the
        vehicle, within ``timeout_s`` (s, session clock); False when the time is up (the one
        timeout rule of every wait here). No polling: a future resolved by the message."""
        if cond():
            return True
        entry = (cond, asyncio.get_running_loop().create_future())
        self._waits.append(entry)
        sleeper = asyncio.ensure_future(self.clock.sleep(timeout_s))
        try:
            await asyncio.wait((entry[1], sleeper), return_when=asyncio.FIRST_COMPLETED)
        finally:
            sleeper.cancel()
            self._waits.remove(entry)
        return entry[1].done() or bool(cond())

    @property
    def reboots(self) -> int:
        """Reboots seen (:class:`gcs.decode.RebootDetector`)."""
        return self.decoder.reboot.reboots

    @property
    def reboot_times(self) -> list[float]:
        """Clock s of each reboot seen."""
        return self.decoder.reboot.times

    @property
    def spec_gravity(self) -> float:
        return self.decoder.spec_gravity

    def depth(self, source: str) -> Sample | None:
        return self.tm.depth.get(source)

    def pilot_gain(self, default: float) -> float:
        """The vehicle's current pilot gain (NAMED_VALUE_FLOAT "PilotGain"), else ``default``."""
        return float(self.tm.pilot_gain.value) if self.tm.pilot_gain else default

    @property
    def latency_s(self) -> float:
        """One-way link latency estimate (s): half the median TIMESYNC round trip; 0 if none."""
        return self.decoder.latency_s

    def send_timesync(self) -> None:
        """Ask the vehicle for a TIMESYNC answer; its round trip feeds :attr:`latency_s`."""
        now_ns = max(1, int(self.clock.now() * 1e9))
        self.link.send(mavlink.MAVLink_timesync_message(0, now_ns))

    def heartbeat_age(self) -> float:
        return math.inf if self.tm.heartbeat is None else self.clock.now() - self.tm.heartbeat.t_rx

    #: traffic younger than this (s) keeps the link alive between lost heartbeats
    TRAFFIC_FRESH_S = 0.5

    def link_age(self) -> float:
        """How long the vehicle has been silent, as the supervisor judges it (s).

        The heartbeat's age, unless other traffic from the vehicle arrived within
        TRAFFIC_FRESH_S: at 1 Hz two heartbeats lost in a row (9 % of the time at 30 %
        loss) must not read as a lost vehicle while its 50 Hz telemetry still flows.
        """
        hb = self.heartbeat_age()
        last = self.decoder.last_rx
        traffic = self.clock.now() - last if last is not None else math.inf
        return hb if traffic > self.TRAFFIC_FRESH_S else min(hb, traffic)

    # -- commands ---------------------------------------------------------------------------
    async def wait_heartbeat(self, timeout_s: float) -> None:
        if not await self.until(lambda: self.tm.heartbeat is not None, timeout_s):
            bad = self.link.stats.bad_signature  # signing: the likely cause, say so
            hint = f" ({bad} frames dropped for a wrong signature: is the signing key right?)" if bad else ""
            raise VehicleError(
                f"no vehicle heartbeat within {timeout_s:g} s on {self.link.transport.description}{hint}")

    async def command(self, command: int, *params: float, timeout_s: float = 1.0, retries: int = 7) -> int:
        """Send COMMAND_LONG and return the ACK's result (a MAV_RESULT), or raise on timeout.

        Resent every ``timeout_s`` up to ``retries`` times (the confirmation field counts
        the tries, as MAVLink asks): on a lossy link a round trip fails often, and a mission
        must not give up on its first lost ACK.
        """
        p = list(params) + [0.0] * (7 - len(params))
        name = mavlink.enums["MAV_CMD"][command].name if command in mavlink.enums["MAV_CMD"] else str(command)
        for attempt in range(retries + 1):
            # an ACK newer than the one stored now answers us; it is read, not taken, so two
            # tasks sending the same command at once (an ABORT's disarm and the mission's own)
            # both return on it — taking it left the second with a KeyError and the mission
            # half shut down (CI, 2026-12-22)
            newer = self._newer_ack(command, self._acks.get(command))  # before the send: its ACK may come at once
            tsys, tcomp = self.link.target
            self.link.send(mavlink.MAVLink_command_long_message(tsys, tcomp, command, attempt, *p))
            if await self.until(newer, timeout_s):
                return self._acks[command][0]
        raise VehicleError(f"{name}: no COMMAND_ACK after {retries + 1} tries of {timeout_s:g} s")

    def _newer_ack(self, command: int, before: tuple[int, float] | None) -> Callable[[], bool]:
        """True once an ACK of ``command`` other than ``before`` (the one stored at the send) is in."""
        return lambda: self._acks.get(command) is not before

    async def arm(self, *, force: bool = False, retry_for_s: float = 5.0) -> None:
        """Arm, retrying while a freshly booted vehicle refuses (ArduSub: ~1.5 s after boot)."""
        deadline = self.clock.now() + retry_for_s
        while True:
            res = await self.command(
                mavlink.MAV_CMD_COMPONENT_ARM_DISARM, 1, FORCE if force else 0
            )
            if res == mavlink.MAV_RESULT_ACCEPTED:
                await self._wait_for(lambda: self.tm.armed, 6.0, "armed state in HEARTBEAT")
                return
            if self.clock.now() >= deadline:
                why = self._last_statustext()
                raise VehicleError(f"arming refused ({RESULT_NAMES.get(res, res)}){': ' + why if why else ''}")
            await self.clock.sleep(0.5)

    async def disarm(self, *, force: bool = False) -> None:
        res = await self.command(mavlink.MAV_CMD_COMPONENT_ARM_DISARM, 0, FORCE if force else 0)
        if res != mavlink.MAV_RESULT_ACCEPTED:
            raise VehicleError(f"disarm refused ({RESULT_NAMES.get(res, res)})")

    async def set_mode(self, mode: str | int) -> None:
        number = MODES[mode] if isinstance(mode, str) else int(mode)
        res = await self.command(mavlink.MAV_CMD_DO_SET_MODE, mavlink.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED, number)
        if res != mavlink.MAV_RESULT_ACCEPTED:
            raise VehicleError(f"mode {MODE_NAMES.get(number, number)} refused ({RESULT_NAMES.get(res, res)})")
        # HEARTBEAT is 1 Hz: allow for a few lost ones
        await self._wait_for(lambda: self.tm.mode == number, 6.0, f"mode {MODE_NAMES.get(number, number)} in HEARTBEAT")

    async def set_message_interval(self, msg_id: int, rate_hz: float) -> int:
        interval_us = -1 if rate_hz <= 0 else 1e6 / rate_hz
        res = await self.command(mavlink.MAV_CMD_SET_MESSAGE_INTERVAL, msg_id, interval_us)
        if res == mavlink.MAV_RESULT_ACCEPTED and rate_hz > 0 and msg_id in mavlink.mavlink_map:
            self.requested[mavlink.mavlink_map[msg_id].msgname] = (rate_hz, self.clock.now())
        return res

    def resend_message_interval(self, msg_id: int, rate_hz: float) -> None:
        """SET_MESSAGE_INTERVAL again, without waiting (the stream guard's; the ACK is kept as any)."""
        tsys, tcomp = self.link.target
        self.link.send(mavlink.MAVLink_command_long_message(
            tsys, tcomp, mavlink.MAV_CMD_SET_MESSAGE_INTERVAL, 0, msg_id, 1e6 / rate_hz, 0, 0, 0, 0, 0))

    async def read_param(self, name: str, timeout_s: float = 1.0, retries: int = 2) -> float | None:
        """PARAM_REQUEST_READ by name; None if the vehicle does not answer (unknown name)."""
        tsys, tcomp = self.link.target
        for _ in range(retries + 1):
            self.tm.params.pop(name, None)
            self.link.send(mavlink.MAVLink_param_request_read_message(tsys, tcomp, name.encode(), -1))
            if await self.until(lambda: name in self.tm.params, timeout_s):
                return self.tm.params[name]
        return None

    async def set_param(self, name: str, value: float, timeout_s: float = 1.0) -> None:
        tsys, tcomp = self.link.target
        self.tm.params.pop(name, None)
        self.link.send(
            mavlink.MAVLink_param_set_message(tsys, tcomp, name.encode(), float(value), mavlink.MAV_PARAM_TYPE_REAL32)
        )
        await self._wait_for(lambda: name in self.tm.params, timeout_s, f"PARAM_VALUE {name}")
        if abs(self.tm.params[name] - value) > 1e-6 * max(1.0, abs(value)):
            raise VehicleError(f"parameter {name}: vehicle kept {self.tm.params[name]:g}, not {value:g}")

    async def gcs_sysid_param(self) -> tuple[str, float] | None:
        """The vehicle's GCS sysid parameter under its 4.7 name, or its 4.5 name."""
        for name in ("MAV_GCS_SYSID", "SYSID_MYGCS"):
            v = await self.read_param(name, timeout_s=0.7, retries=3)
            if v is not None:
                return name, v
        return None

    async def setup_signing(self, key: bytes, timeout_s: float = 1.5, retries: int = 2) -> None:
        """Install a MAVLink 2 signing key on the vehicle (SETUP_SIGNING), then sign with it.

        ArduSub takes SETUP_SIGNING only while disarmed and does not acknowledge it; success
        shows as the vehicle's frames arriving signed with ``key``, which is waited for. The
        link signs with ``key`` from then on (it is switched to it if it was not already),
        because the vehicle then drops unsigned input. The initial timestamp is now (10 us
        units since 2015-01-01). An all-zero key disables signing on the vehicle (sent with
        timestamp 0, the message's "disable" form); the link is then left as it was.

        The key travels in clear inside SETUP_SIGNING: do this over a link you trust (the
        tether, USB). The frame is not written to the tlog.

        Raises
        ------
        VehicleError
            The vehicle is armed or not heard yet (refused locally, nothing sent), or it
            never started signing with the key.
        ValueError
            ``key`` is not 32 bytes.
        """
        key = bytes(key)
        if len(key) != KEY_LEN:
            raise ValueError(f"a signing key is {KEY_LEN} bytes, got {len(key)}")
        if self.tm.heartbeat is None:
            raise VehicleError("SETUP_SIGNING: no vehicle heartbeat yet, so it is not known to be disarmed")
        if self.tm.armed:
            raise VehicleError("SETUP_SIGNING refused: the vehicle is armed (ArduSub takes it only while disarmed); "
                               "disarm first")
        disable = not any(key)
        tsys, tcomp = self.link.target
        for _ in range(retries + 1):
            ts = 0 if disable else signing_timestamp(self.clock.wall_epoch_s() + self.clock.now())
            self.link.send(mavlink.MAVLink_setup_signing_message(tsys, tcomp, list(key), ts))
            if disable:
                return  # nothing to wait for: the vehicle's frames simply arrive unsigned
            if not self.link.signing_key_is(key):
                self.link.enable_signing(key)
            if await self.until(lambda: self.link.vehicle_signs, timeout_s):
                return
        raise VehicleError(f"SETUP_SIGNING: the vehicle did not start signing with our key after {retries + 1} tries "
                           f"of {timeout_s:g} s")

    async def _wait_for(self, cond: Callable[[], object], timeout_s: float, what: str) -> None:
        if not await self.until(cond, timeout_s):
            raise VehicleError(f"timed out after {timeout_s:g} s waiting for {what}")

    def _last_statustext(self) -> str:
        return self.tm.statustext[-1][2] if self.tm.statustext else ""
