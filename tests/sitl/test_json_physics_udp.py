"""The JSON physics exchange over real UDP loopback sockets, against a fake "firmware".

The fake firmware does what ArduPilot's SIM_JSON does: it sends one servo packet per
frame (struct-packed by hand from the documented layout) from its own socket to the
server, and waits for the JSON line sent back to that socket. Results are compared with a
:class:`BlueROV2Sim` stepped directly and with closed forms. Timeouts below are safety
nets for a broken server, never assertions.
"""

from __future__ import annotations

import asyncio
import json
import math
import struct

import numpy as np
import pytest
from numpy.testing import assert_allclose

from sitl.firmware_battery import firmware_battery_v
from sitl.json_physics import JsonPhysics, serve_json_physics
from sitl.model import BlueROV2Sim
from sitl.params import GRAVITY_M_S2, VehicleParams
from sitl.thrusters import ardusub_mix, outputs_to_pwm

G = GRAVITY_M_S2
RATE = 400
DT = 1.0 / RATE
_SAFETY_S = 10.0


class FakeFirmware(asyncio.DatagramProtocol):
    """ArduPilot SITL's side of the exchange on a UDP socket of its own."""

    def __init__(self):
        self.replies: asyncio.Queue[bytes] = asyncio.Queue()
        self.transport = None

    def connection_made(self, transport):
        self.transport = transport

    def datagram_received(self, data, addr):
        self.replies.put_nowait(data)

    def send_raw(self, data: bytes) -> None:
        self.transport.sendto(data)

    def send(self, count: int, pwm6=(1500,) * 6, rate: int = RATE, channels: int = 16) -> None:
        rest = (1500,) * (channels - 6)  # what ArduSub drives on outputs 7.. (lights, gimbal)
        if channels == 16:
            self.send_raw(struct.pack("<HHI16H", 18458, rate, count, *pwm6, *rest))
        else:
            self.send_raw(struct.pack("<HHI32H", 29569, rate, count, *pwm6, *rest))

    async def reply(self) -> dict:
        data = await asyncio.wait_for(self.replies.get(), _SAFETY_S)
        assert data.startswith(b"\n") and data.endswith(b"\n")
        return json.loads(data)

    async def frame(self, count: int, pwm6=(1500,) * 6, **kw) -> dict:
        self.send(count, pwm6, **kw)
        return await self.reply()

    async def run(self, first: int, n: int, pwm6=(1500,) * 6) -> list[dict]:
        return [await self.frame(first + k, pwm6) for k in range(n)]


@pytest.fixture
async def server():
    """(physics, make_firmware): a server on a free loopback port; firmwares connect to it."""
    physics = JsonPhysics(seed=0, initial_depth_m=5.0, log=lambda text: None)
    ready = asyncio.get_running_loop().create_future()
    task = asyncio.create_task(serve_json_physics("127.0.0.1", 0, physics,
                                                  ready=ready.set_result, log=_NullLog()))
    endpoint = (await asyncio.wait_for(ready, _SAFETY_S))[0]
    host, port = endpoint.removeprefix("udp:").rsplit(":", 1)
    transports = []

    async def make_firmware() -> FakeFirmware:
        loop = asyncio.get_running_loop()
        transport, fw = await loop.create_datagram_endpoint(FakeFirmware, remote_addr=(host, int(port)))
        transports.append(transport)
        return fw

    yield physics, make_firmware
    for t in transports:
        t.close()
    task.cancel()
    with pytest.raises(asyncio.CancelledError):
        await task


class _NullLog:
    def write(self, text):
        pass

    def flush(self):
        pass


def _direct(pwm6, n, depth=5.0):
    """The same vehicle stepped directly, frame by frame: positions and NED velocities."""
    sim = BlueROV2Sim(seed=0, initial_depth_m=depth, physics_rate_hz=RATE)
    sim.thruster_bank.set_supply_v(firmware_battery_v(12.6, pwm6))  # the firmware's voltage (stock SITL)
    sim.set_pwm(pwm6)
    pos = []
    for _ in range(n):
        sim.step(DT)
        pos.append(sim.eta[:3])
    return np.array(pos), sim


def _heave_reference(z0, t_end, h=1e-4):
    """1-DoF heave from rest, RK4: (m - Z_wdot) w_dot = W - B + Z_w w + Z_w|w| |w| w (NED)."""
    vp = VehicleParams()
    m = vp.mass - vp.added_mass[2]
    zl, zq = vp.linear_damping[2], vp.quadratic_damping[2]

    def f(w):
        return (vp.weight_n - vp.buoyancy_n + zl * w + zq * abs(w) * w) / m

    z, w = z0, 0.0
    for _ in range(int(round(t_end / h))):
        k1 = f(w)
        k2 = f(w + 0.5 * h * k1)
        k3 = f(w + 0.5 * h * k2)
        k4 = f(w + h * k3)
        z += h * (w + h / 6 * (k1 + k2 + k3))  # exact position increment for RK4 in w
        w += h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    return z, w


async def test_neutral_second_rises_at_the_buoyancy_rate(server):
    physics, make_firmware = server
    fw = await make_firmware()
    states = await fw.run(0, RATE)  # 1 s of neutral PWM at 400 Hz frames

    t = np.array([s["timestamp"] for s in states])
    assert_allclose(t, DT * np.arange(1, RATE + 1), rtol=0, atol=1e-12)
    assert_allclose(np.diff(t), DT, rtol=0, atol=1e-12)

    pos = np.array([s["position"] for s in states])
    want, sim = _direct([1500] * 6, RATE)
    assert_allclose(pos, want, rtol=0, atol=1e-12)  # the served physics is the model's
    assert np.all(np.diff(pos[:, 2]) < 0)  # rising all along

    z_ref, w_ref = _heave_reference(5.0, 1.0)
    assert_allclose(pos[-1, 2], z_ref, rtol=0, atol=1e-6)
    assert_allclose(states[-1]["velocity"], [0.0, 0.0, w_ref], rtol=0, atol=1e-6)

    vp = VehicleParams()
    a_up = (vp.buoyancy_n - vp.weight_n) / (vp.mass - vp.added_mass[2])  # buoyancy imbalance
    acc = np.array([s["imu"]["accel_body"] for s in states])
    assert_allclose(acc[:, :2], 0.0, atol=1e-12)
    assert np.all(acc[:, 2] <= -G + 1e-12) and np.all(acc[:, 2] >= -G - a_up - 1e-12)
    assert_allclose(acc[0, 2], -G - a_up, rtol=0, atol=1e-4)  # from rest: no drag yet
    # the accelerations integrate to the velocities reported (level: body z = down)
    assert_allclose(np.sum(acc[:, 2] + G) * DT, states[-1]["velocity"][2], rtol=0, atol=1e-12)
    assert physics.stats.frames == RATE and physics.stats.bad == 0


async def test_full_down_thrust_on_the_vertical_thrusters_dives(server):
    physics, make_firmware = server
    down = outputs_to_pwm(ardusub_mix(0, 0, 0, -1.0, 0, 0))  # ArduSub: throttle -1 is down
    assert_allclose(down, [1500, 1500, 1500, 1500, 1900, 1900])
    fw = await make_firmware()
    pwm6 = tuple(int(x) for x in down)
    states = await fw.run(0, RATE, pwm6)

    pos = np.array([s["position"] for s in states])
    want, _sim = _direct(pwm6, RATE)
    assert_allclose(pos, want, rtol=0, atol=1e-12)
    assert pos[-1, 2] > 5.0 + 0.3  # dived (down increases); ~0.4 m in the first second
    assert np.all(np.diff(pos[20:, 2]) > 0)  # after the motor lag: going down all along
    assert states[-1]["velocity"][2] > 0.3
    acc = np.array([s["imu"]["accel_body"] for s in states])
    assert acc[10, 2] > -G + 0.5  # accelerating down: the accelerometer reads less than g


async def test_frame_count_reset_restarts_the_simulation(server):
    physics, make_firmware = server
    fw = await make_firmware()
    first = await fw.run(0, 200, (1500, 1500, 1500, 1500, 1900, 1900))
    again = await fw.run(0, 3, (1500, 1500, 1500, 1500, 1900, 1900))  # the firmware rebooted
    assert physics.stats.restarts == 1
    assert_allclose([s["timestamp"] for s in again], [DT, 2 * DT, 3 * DT], rtol=0, atol=1e-15)
    for a, b in zip(first[:3], again, strict=True):
        assert a == b  # bit-identical: the same seed, from the same initial state
    assert physics.sim.time_s == pytest.approx(3 * DT, abs=1e-12)


async def test_a_repeated_frame_gets_no_second_step(server):
    physics, make_firmware = server
    fw = await make_firmware()
    await fw.run(0, 10)
    fw.send(10)
    fw.send(10)  # SIM_JSON resends a frame it got no answer to
    r1 = await asyncio.wait_for(fw.replies.get(), _SAFETY_S)
    r2 = await asyncio.wait_for(fw.replies.get(), _SAFETY_S)
    assert r1 == r2  # the same answer again
    assert physics.stats.repeats == 1 and physics.stats.frames == 11
    assert physics.sim.time_s == pytest.approx(11 * DT, abs=1e-12)
    nxt = await fw.frame(11)
    assert_allclose(nxt["timestamp"], json.loads(r1)["timestamp"] + DT, rtol=0, atol=1e-15)


async def test_a_late_frame_is_ignored(server):
    physics, make_firmware = server
    fw = await make_firmware()
    await fw.run(0, 21)
    fw.send(15)  # a reordered, stale datagram
    nxt = await fw.frame(21)  # the first answer after it is the one for frame 21
    assert_allclose(nxt["timestamp"], 22 * DT, rtol=0, atol=1e-15)
    assert fw.replies.empty()
    assert physics.stats.stale == 1 and physics.stats.restarts == 0


async def test_garbage_datagrams_are_ignored_and_counted(server):
    physics, make_firmware = server
    fw = await make_firmware()
    await fw.run(0, 5)
    garbage = [  # (an empty datagram is in the parser's test: asyncio does not send one)
        b"hello",
        b"\x1a\x48" + bytes(37),  # right magic, 39 bytes
        struct.pack("<HHI16H", 12345, RATE, 5, *[1500] * 16),  # wrong magic
        struct.pack("<HHI32H", 18458, RATE, 5, *[1500] * 32),  # 16-channel magic, 32 channels
        struct.pack("<HHI16H", 18458, 0, 5, *[1500] * 16),  # frame rate 0
        b"\n{\"timestamp\":1}\n",  # our own kind of line sent back
    ]
    for g in garbage:
        fw.send_raw(g)
    nxt = await fw.frame(5)  # still serving, and nothing was stepped by the garbage
    assert_allclose(nxt["timestamp"], 6 * DT, rtol=0, atol=1e-15)
    assert fw.replies.empty()
    assert physics.stats.bad == len(garbage) and physics.stats.frames == 6


async def test_32_channel_packets_are_served_the_same(server):
    physics, make_firmware = server
    fw16 = await make_firmware()
    s16 = await fw16.run(0, 40, (1600, 1400, 1500, 1500, 1700, 1700))
    fw = await make_firmware()  # a new address: a new firmware, the simulation restarts
    s32 = [await fw.frame(k, (1600, 1400, 1500, 1500, 1700, 1700), channels=32) for k in range(40)]
    assert physics.stats.restarts == 1
    assert s16 == s32


async def test_replies_go_to_the_sender_of_each_packet(server):
    physics, make_firmware = server
    a = await make_firmware()
    await a.run(0, 3)
    b = await make_firmware()
    sb = await b.frame(0)
    assert a.replies.empty()
    assert_allclose(sb["timestamp"], DT, rtol=0, atol=1e-15)
    assert math.isfinite(sb["position"][2])
