"""BlueROV2 physics for real ArduSub firmware: ArduPilot SITL's "JSON" backend.

ArduPilot's SITL (``sim_vehicle.py -v ArduSub --model JSON`` or ``ardusub --model
JSON:<ip>``) can take its physics from an external program. Every physics frame the
firmware sends one binary *servo packet* over UDP to port 9002 and waits for the answer;
the physics program advances its model by one frame and answers, to the address the packet
came from, with one line of JSON text describing the vehicle's state. The firmware runs
its real mixing, failsafes, EKF and MAVLink on that state.

The servo packet is decoded by :mod:`sitl.servo_packet` (16 or 32 channels).

Reply: ``"\\n" + {...} + "\\n"`` with, NED world frame and SI units::

    timestamp      s, physics time (absolute, not the step)
    imu.gyro       [p, q, r] rad/s, body frame
    imu.accel_body [ax, ay, az] m/s^2, body frame: the specific force an accelerometer reads
    position       [north, east, down] m; down is the depth, which ArduSub's SITL
                   barometer turns into water pressure
    attitude       [roll, pitch, yaw] rad (zyx Euler angles)
    velocity       [vn, ve, vd] m/s
    battery        {"voltage": V, "current": A}: the thrusters' supply and draw. ArduSub ignores it and
                   reports its own SITL model, which the thrusters here follow (:mod:`sitl.firmware_battery`)

The firmware's parser is ``strstr``/``sscanf`` based, not a JSON parser: a value must
follow its ``"key":`` with no space, so the reply is written with compact separators.

Frame sequencing (what ``SIM_JSON`` and ArduPilot's example backends expect)
----------------------------------------------------------------------------
- Lock step: each new frame advances the physics by exactly ``1 / frame_rate`` s and
  gets exactly one reply, whose timestamp is ``1 / frame_rate`` after the previous one.
  The simulator's fixed RK4 rate is chosen as a whole multiple of the frame rate, at
  least 200 Hz (400 Hz frames -> one 400 Hz substep a frame), so physics time and the
  reported timestamp agree exactly.
- ``frame_count`` equal to the last one: a repeat. The firmware resends the same frame
  when it waited about a second for an answer (the answer was lost, or this program was
  restarted). It gets the previous answer again, with no second step; a lock-stepped
  firmware cannot make progress without an answer.
- ``frame_count`` lower than the last: a firmware restart when it is 0 or more than
  :data:`REORDER_WINDOW_FRAMES` behind (the simulation restarts from its initial state and
  physics time from 0, which ``SIM_JSON`` reads as "physics reset"); otherwise a late,
  reordered datagram, ignored without an answer.
- ``frame_count`` more than one ahead: frames were lost; counted, and the physics still
  takes one frame's step (time is the firmware's, which only saw answered frames).
- A packet from a different address than the current firmware restarts the simulation
  (a new firmware process; SITL sends from a fresh port each time it starts).
- Anything that is not a servo packet (wrong size or magic, frame rate 0) is ignored
  and counted.

Motors: SERVO1..SERVO6 are ArduSub's motors 1..6 (SERVOn_FUNCTION = Motor1..6, the
default), mapped in order to :meth:`sitl.model.BlueROV2Sim.set_pwm`. A pulse below
:data:`NO_PULSE_BELOW_US` (SITL sends 0 on outputs it is not driving, e.g. during boot) is
taken as no signal: the ESC holds the motor stopped, like 1500 us (not clamped to
1100 us, which would be full reverse).

:class:`JsonPhysics` is the pure exchange (bytes in, bytes out, no I/O, no clock);
:func:`serve_json_physics` puts it on a UDP socket (``python -m sitl --json-physics``).
"""

from __future__ import annotations

import argparse
import asyncio
import json
import math
import sys
from collections.abc import Callable, Hashable, Sequence
from dataclasses import dataclass
from typing import Any, TextIO, cast

import numpy as np
import numpy.typing as npt

from sitl.firmware_battery import SIM_BATT_VOLTAGE_DEFAULT, firmware_battery_v
from sitl.model import BlueROV2Sim
from sitl.net import is_loopback, parse_endpoint
from sitl.params import GRAVITY_M_S2
from sitl.rigid_body import rotation_matrix
from sitl.servo_packet import (
    SERVO_MAGIC_16,
    SERVO_MAGIC_32,
    ServoPacket,
    ServoPacketError,
    pack_servo_packet,
    parse_servo_packet,
)
from sitl.thrusters import PWM_NEUTRAL_US

__all__ = ["SERVO_MAGIC_16", "SERVO_MAGIC_32", "DEFAULT_ENDPOINT", "REORDER_WINDOW_FRAMES", "NO_PULSE_BELOW_US",
           "MIN_PHYSICS_RATE_HZ", "ServoPacket", "ServoPacketError", "parse_servo_packet", "pack_servo_packet",
           "physics_rate_for", "specific_force_body", "JsonPhysicsStats", "JsonPhysics", "parse_json_endpoint",
           "check_args", "serve_json_physics", "serve_from_args"]

DEFAULT_ENDPOINT = ("127.0.0.1", 9002)  #: where ArduPilot SITL sends its servo packets
REORDER_WINDOW_FRAMES = 64  #: a lower frame_count within this many frames is a late datagram
NO_PULSE_BELOW_US = 800.0  #: shorter pulses (SITL's 0 on idle outputs) are no signal
MIN_PHYSICS_RATE_HZ = 200.0  #: BlueROV2Sim's lowest RK4 rate
_MOTOR_CHANNELS = (1, 2, 3, 4, 5, 6)  # SERVO1..6 = ArduSub motors 1..6
FloatArray = npt.NDArray[np.float64]


# --- physics helpers ----------------------------------------------------------------------

def physics_rate_for(frame_rate_hz: float) -> float:
    """The RK4 rate (Hz) used for a frame rate: the smallest whole multiple >= 200 Hz.

    A frame is then a whole number of substeps, so the physics advances exactly one frame.
    """
    k = max(1, math.ceil(MIN_PHYSICS_RATE_HZ / float(frame_rate_hz) - 1e-9))
    return float(frame_rate_hz) * k


def specific_force_body(v_ned_before_m_s: npt.ArrayLike, v_ned_after_m_s: npt.ArrayLike, dt_s: float,
                        euler_rad: Sequence[float], gravity_m_s2: float = GRAVITY_M_S2) -> FloatArray:
    """Accelerometer reading (specific force) over a frame, body axes (m/s^2).

    ``f = R^T (a - g)`` with ``a = (v_after - v_before) / dt`` the mean NED acceleration of
    the body origin over the frame, ``g = [0, 0, +g]`` (NED, down) and ``R`` the
    body-to-NED rotation (paper eq. 9) at the end of the frame. Differencing the NED
    velocity includes the rotating-frame term of the body-axis form ``nu_dot + omega x v``,
    and makes the integral of the reported acceleration match the reported velocity
    change exactly. ArduPilot's sign convention: at rest the reading is [0, 0, -g] (the
    support, here buoyancy, pushes up).

    Parameters
    ----------
    v_ned_before_m_s, v_ned_after_m_s : array_like, shape (3,)
        NED velocity at the start and end of the frame (m/s).
    dt_s : float
        Frame length (s), > 0.
    euler_rad : array_like, shape (3,)
        Roll, pitch, yaw at the end of the frame (rad).
    gravity_m_s2 : float
        The model's gravity (m/s^2).
    """
    a_ned = (np.asarray(v_ned_after_m_s, float) - np.asarray(v_ned_before_m_s, float)) / dt_s
    a_ned[2] -= gravity_m_s2
    r = rotation_matrix(float(euler_rad[0]), float(euler_rad[1]), float(euler_rad[2]))
    return r.T @ a_ned


def _velocity_ned(sim: BlueROV2Sim) -> FloatArray:
    eta, nu = sim.eta, sim.nu
    return rotation_matrix(eta[3], eta[4], eta[5]) @ nu[:3]


# --- the exchange -------------------------------------------------------------------------

@dataclass
class JsonPhysicsStats:
    """Counters of the exchange.

    Attributes
    ----------
    frames : int
        Frames stepped and answered.
    repeats : int
        Repeated frame_count: answered again, not stepped.
    stale : int
        Late (reordered) frames ignored.
    missed : int
        Frames the firmware counted that never arrived (gaps in frame_count).
    restarts : int
        Simulation restarts (firmware restart or a new firmware address).
    bad : int
        Datagrams that were not servo packets.
    """

    frames: int = 0
    repeats: int = 0
    stale: int = 0
    missed: int = 0
    restarts: int = 0
    bad: int = 0


class JsonPhysics:
    """The ArduPilot JSON exchange on a :class:`~sitl.model.BlueROV2Sim` (pure: bytes in, bytes out).

    Parameters
    ----------
    seed : int
        Seed of the current and sensor noise of each (re)started simulation.
    initial_depth_m : float
        Depth (m, +down) the vehicle starts at, at rest, on every (re)start.
    make_sim : callable, optional
        ``make_sim(physics_rate_hz) -> BlueROV2Sim``, called on every (re)start; by
        default ``BlueROV2Sim(seed=seed, initial_depth_m=initial_depth_m,
        physics_rate_hz=physics_rate_hz)``.
    log : callable, optional
        ``log(text)`` for one-line notices (connection, restarts, frame-rate changes).
    battery_v : float
        The firmware's SIM_BATT_VOLTAGE (V): the thrusters run at the voltage it reports for it.
    """

    def __init__(self, seed: int = 0, initial_depth_m: float = 0.0, *,
                 make_sim: Callable[[float], BlueROV2Sim] | None = None,
                 log: Callable[[str], None] | None = None,
                 battery_v: float = SIM_BATT_VOLTAGE_DEFAULT) -> None:
        if not (math.isfinite(battery_v) and battery_v > 0):
            raise ValueError(f"battery_v: expected a positive voltage (V), got {battery_v!r}")
        self.battery_v = float(battery_v)
        if make_sim is None:
            def make_sim(rate_hz: float) -> BlueROV2Sim:
                return BlueROV2Sim(seed=seed, initial_depth_m=initial_depth_m, physics_rate_hz=rate_hz)
        self._make_sim = make_sim
        self.log = log  #: ``log(text)`` for notices, or None
        self.stats = JsonPhysicsStats()
        self.sim: BlueROV2Sim | None = None  #: the simulation in use (None before the first frame)
        self._peer: Hashable | None = None
        self._last_frame = -1
        self._rate_hz = 0
        self._t_seg_s = 0.0  # physics time at the last frame-rate change
        self._n_seg = 0  # frames since then
        self._v_ned = np.zeros(3)
        self._pwm: list[float] | None = None
        self._reply: bytes | None = None

    @property
    def time_s(self) -> float:
        """Physics time of the last answer (s); 0 before the first frame."""
        return self._t_seg_s + self._n_seg / self._rate_hz if self._rate_hz else 0.0

    @property
    def frame_rate_hz(self) -> int:
        """The firmware's frame rate (Hz) last seen; 0 before the first frame."""
        return self._rate_hz

    def handle(self, data: bytes, peer: Hashable | None = None) -> bytes | None:
        """Take one datagram from the firmware; the reply to send back, or None.

        Parameters
        ----------
        data : bytes
            The datagram.
        peer : hashable, optional
            Its source address; a change of address restarts the simulation.

        Returns
        -------
        bytes or None
            The JSON line (``b"\\n{...}\\n"``) for a new or repeated frame; None for
            anything ignored (not a servo packet, a late frame).
        """
        try:
            pkt = parse_servo_packet(data)
        except ServoPacketError:
            self.stats.bad += 1
            return None
        if self.sim is None:
            self._log(f"firmware connected from {_fmt_peer(peer)} ({pkt.frame_rate_hz} Hz frames)")
            self._start(pkt, peer)
        elif peer is not None and peer != self._peer:
            self._log(f"new firmware at {_fmt_peer(peer)}: restarting the simulation")
            self._restart(pkt, peer)
        elif pkt.frame_count == self._last_frame:
            self.stats.repeats += 1
            return self._reply
        elif pkt.frame_count < self._last_frame:
            if pkt.frame_count != 0 and self._last_frame - pkt.frame_count <= REORDER_WINDOW_FRAMES:
                self.stats.stale += 1
                return None
            self._log(f"firmware restarted (frame {pkt.frame_count} after {self._last_frame}): "
                      "restarting the simulation")
            self._restart(pkt, peer)
        elif pkt.frame_count > self._last_frame + 1:
            self.stats.missed += pkt.frame_count - self._last_frame - 1
        if pkt.frame_rate_hz != self._rate_hz:
            # SIM_RATE_HZ changed at run time: later frames are 1/new rate long; the RK4
            # rate stays, carrying any fraction of a substep (BlueROV2Sim.step)
            self._log(f"frame rate {self._rate_hz} -> {pkt.frame_rate_hz} Hz")
            self._t_seg_s, self._n_seg = self.time_s, 0
            self._rate_hz = pkt.frame_rate_hz
        self._last_frame = pkt.frame_count
        self._reply = self._step(pkt)
        return self._reply

    # --- internals ------------------------------------------------------------------------
    def _log(self, text: str) -> None:
        if self.log is not None:
            self.log(text)

    def _start(self, pkt: ServoPacket, peer: Hashable | None) -> None:
        self.sim = self._make_sim(physics_rate_for(pkt.frame_rate_hz))
        self._peer = peer
        self._rate_hz = pkt.frame_rate_hz
        self._t_seg_s, self._n_seg = 0.0, 0
        self._v_ned = _velocity_ned(self.sim)
        self._pwm = None  # nothing commanded to the new sim yet

    def _restart(self, pkt: ServoPacket, peer: Hashable | None) -> None:
        self.stats.restarts += 1
        self._start(pkt, peer)

    def _motor_pwm(self, pwm_us: tuple[int, ...]) -> list[float]:
        out = []
        for ch in _MOTOR_CHANNELS:
            v = float(pwm_us[ch - 1])
            out.append(PWM_NEUTRAL_US if v < NO_PULSE_BELOW_US else v)
        return out

    def _step(self, pkt: ServoPacket) -> bytes:
        sim = self.sim
        assert sim is not None  # started by handle() before the first step
        dt = 1.0 / pkt.frame_rate_hz
        pwm = self._motor_pwm(pkt.pwm_us)
        if pwm != self._pwm:  # skip the T200 table look-ups (~15% of a frame) when unchanged
            # the voltage the firmware reports for this frame's outputs drives the thrusters
            sim.thruster_bank.set_supply_v(firmware_battery_v(self.battery_v, pkt.pwm_us))
            sim.set_pwm(pwm)
            self._pwm = pwm
        sim.step(dt)
        self._n_seg += 1
        self.stats.frames += 1
        eta, nu = sim.eta.tolist(), sim.nu.tolist()
        v_ned = _velocity_ned(sim)
        accel = specific_force_body(self._v_ned, v_ned, dt, eta[3:6])
        self._v_ned = v_ned
        volts = sim.thruster_bank.supply_v
        state = {
            "timestamp": self.time_s,
            "imu": {"gyro": [nu[3], nu[4], nu[5]], "accel_body": [float(x) for x in accel]},
            "position": [eta[0], eta[1], eta[2]],
            "attitude": [eta[3], eta[4], eta[5]],
            "velocity": [float(x) for x in v_ned],
            "battery": {"voltage": volts, "current": float(np.sum(sim.power_w)) / volts},
        }
        # compact separators: SIM_JSON reads the value right after '"key":'
        text = json.dumps(state, separators=(",", ":"), allow_nan=False)
        return ("\n" + text + "\n").encode("ascii")


def _fmt_peer(peer: Hashable | None) -> str:
    if isinstance(peer, tuple) and len(peer) >= 2:
        return f"{peer[0]}:{peer[1]}"
    return "?" if peer is None else str(peer)


# --- command line and server ------------------------------------------------------------

def parse_json_endpoint(text: str) -> tuple[str, int]:
    """``[udp:][HOST:]PORT`` -> (host, port); the host defaults to 127.0.0.1.

    Raises
    ------
    ValueError
        With the reason (:func:`sitl.net.parse_endpoint`).
    """
    return parse_endpoint(text, "udp", default_host=DEFAULT_ENDPOINT[0])


def check_args(args: argparse.Namespace) -> tuple[str, int]:
    """Validate ``python -m sitl --json-physics ...``; the UDP endpoint to bind.

    In this mode the firmware speaks MAVLink and sets the pace, so the options of the
    embedded ArduSub (``--listen``, ``--udp-out``, ``--param``, ``--speedup``,
    ``--tick-hz``) are refused rather than silently ignored.

    Raises
    ------
    ValueError
        With the reason.
    """
    host, port = parse_json_endpoint(args.json_physics)
    if args.listen is not None or args.udp_out is not None:
        raise ValueError("--json-physics serves physics only: MAVLink comes from the ArduSub "
                         "firmware (connect to its port, e.g. tcp:127.0.0.1:5760)")
    if args.param:
        raise ValueError("--param does not apply with --json-physics: set ArduSub parameters "
                         "in the firmware (e.g. sim_vehicle.py --add-param-file)")
    if args.speedup != 1.0 or args.tick_hz != 100.0:
        raise ValueError("--speedup/--tick-hz do not apply with --json-physics: the firmware "
                         "sets the pace (its own --speedup)")
    if not args.bind_any and not is_loopback(host):
        raise ValueError(f"refusing to listen on {host}: not a loopback address; anyone who can "
                         "reach it could reset the simulation. Pass --bind-any to allow it.")
    return host, port


class _Protocol(asyncio.DatagramProtocol):
    def __init__(self, physics: JsonPhysics) -> None:
        self.physics = physics
        self.transport: asyncio.DatagramTransport | None = None

    def connection_made(self, transport: asyncio.BaseTransport) -> None:
        self.transport = cast(asyncio.DatagramTransport, transport)  # from create_datagram_endpoint

    def datagram_received(self, data: bytes, addr: tuple[Any, ...]) -> None:
        reply = self.physics.handle(data, addr)
        if reply is not None and self.transport is not None:
            self.transport.sendto(reply, addr)  # SIM_JSON listens where it sent from

    def error_received(self, exc: Exception) -> None:  # e.g. ICMP port unreachable: keep going
        pass


async def serve_json_physics(host: str = DEFAULT_ENDPOINT[0], port: int = DEFAULT_ENDPOINT[1],
                             physics: JsonPhysics | None = None, *,
                             ready: Callable[[list[str]], None] | None = None,
                             log: TextIO | None = None) -> None:
    """Serve ``physics`` to ArduPilot SITL on UDP ``host:port`` until cancelled.

    Parameters
    ----------
    host, port : str, int
        Where to receive servo packets (port 0 picks a free port).
    physics : JsonPhysics, optional
        The exchange (a fresh ``JsonPhysics()`` by default); its notices go to ``log``
        unless it was given its own.
    ready : callable, optional
        Called once with ``["udp:HOST:PORT"]`` (the port actually bound).
    log : file-like, optional
        Where notices are printed (stderr by default).
    """
    log = log or sys.stderr

    def say(text: str) -> None:
        print(f"sitl: {text}", file=log, flush=True)

    physics = physics or JsonPhysics()
    if physics.log is None:
        physics.log = say
    loop = asyncio.get_running_loop()
    transport, _proto = await loop.create_datagram_endpoint(lambda: _Protocol(physics),
                                                            local_addr=(host, port))
    bound = transport.get_extra_info("sockname")
    endpoint = f"udp:{bound[0]}:{bound[1]}"
    say(f"BlueROV2 physics for ArduPilot SITL (JSON) on {endpoint}; start ArduSub with "
        f"--model JSON:{bound[0]}")
    if ready is not None:
        ready([endpoint])
    try:
        await asyncio.Event().wait()
    finally:
        transport.close()
        s = physics.stats
        say(f"JSON physics: {s.frames} frames, {s.repeats} repeated, {s.stale} late, "
            f"{s.missed} missed, {s.restarts} restarts, {s.bad} bad datagrams")


async def serve_from_args(args: argparse.Namespace, *, ready: Callable[[list[str]], None] | None = None,
                          log: TextIO | None = None) -> None:
    """``serve_json_physics`` from the parsed ``python -m sitl`` command line."""
    host, port = check_args(args)
    physics = JsonPhysics(seed=args.seed, initial_depth_m=args.initial_depth,
                          battery_v=getattr(args, "battery_v", None) or SIM_BATT_VOLTAGE_DEFAULT)
    await serve_json_physics(host, port, physics, ready=ready, log=log)
