"""Shared helpers of the reliability figures."""

from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
PROFILES = ROOT / "profiles"
TUNED = PROFILES / "tuned-smcft-50hz.yaml"


@pytest.fixture
def profile():
    """Load a shipped profile (default: the tuned 50 Hz one) with dotted overrides."""
    from gcs.profile import load_profile

    def load(name: str = "tuned-smcft-50hz.yaml", **overrides):
        return load_profile(PROFILES / name, overrides={k.replace("__", "."): v for k, v in overrides.items()} or None)

    return load


def frames_of(data: bytes):
    """Split raw bytes into (message, frame bytes) with an independent codec."""
    from gcs.link.codec import Codec

    c = Codec(0, 0)
    return [(m, bytes(m.get_msgbuf())) for m in c.decode(data)]


def is_neutral(mc) -> bool:
    """A MANUAL_CONTROL that commands no motion (ArduSub: z = 500 is zero throttle)."""
    return (mc.x, mc.y, mc.z, mc.r) == (0, 0, 500, 0) and (mc.s, mc.t) in ((0, 0),)


class Flight:
    """A dry run with spies: what the app sent (before faults), the vehicle's truth over time."""

    def __init__(self):
        self.sent = []  # (clock s, bytes) written by the app, before the fault injector
        self.hb_rx = []  # clock s at which the app got a vehicle HEARTBEAT
        self.truth = []  # (vehicle s, truth depth m, armed, failsafe_active, pwm tuple) after every advance
        self.res = None
        self.mission = None
        self.vehicle = None
        self.transport = None
        self.clock = None

    def manual_controls(self):
        return [(t, m) for t, d in self.sent for m, _ in frames_of(d) if m.get_type() == "MANUAL_CONTROL"]

    def truth_arrays(self):
        import numpy as np

        t = np.array([r[0] for r in self.truth])
        depth = np.array([r[1] for r in self.truth])
        armed = np.array([r[2] for r in self.truth])
        fs = np.array([r[3] for r in self.truth])
        pwm = np.array([r[4] for r in self.truth])
        return t, depth, armed, fs, pwm


def fly_sim(prof, faults=None, fault_seed=1, rx_hook=None, operator=None, out_dir=None, vehicle_hook=None):
    """Fly ``prof`` on the in-process simulator with the runtime's own session and wrapper.

    rx_hook(clock, mission, data) -> data alters the vehicle's output before it enters the
    link (and the fault injector); operator(flight) is a coroutine run beside the mission.
    """
    import asyncio

    from gcs.runtime.runner import LinkOptions, execute, sim_session

    fl = Flight()

    async def go():
        session, vehicle = sim_session(prof, opts=LinkOptions(faults=faults, fault_seed=fault_seed))
        clock = session.clock
        tr = session.link.transport
        inner = getattr(tr, "inner", tr)
        fl.vehicle, fl.transport, fl.clock = vehicle, tr, clock

        def on_msg(msg, t):
            if msg.get_type() == "HEARTBEAT" and msg.type == 12:  # MAV_TYPE_SUBMARINE
                fl.hb_rx.append(t)

        session.link.subscribe(on_msg)
        write = tr.write

        def spy_write(data):
            fl.sent.append((clock.now(), bytes(data)))
            write(data)

        tr.write = spy_write  # Link.send calls transport.write: the app's bytes, pre-faults

        def spy_vehicle(v):
            advance = v.advance

            def spy_advance(dt):
                advance(dt)
                fl.truth.append((v.time_s, float(v.sim.depth_m), bool(v.armed), bool(v.failsafe_active),
                                 tuple(int(p) for p in v.sim.pwm_us)))

            v.advance = spy_advance

        spy_vehicle(vehicle)
        fl.spy_vehicle = spy_vehicle
        if rx_hook is not None:
            def deliver():
                data = inner.vehicle.read_outgoing(inner.link_id)
                data = rx_hook(clock, fl.mission, data) if data else data
                if data and inner.on_data:
                    inner.on_data(data)

            inner.deliver = deliver
        tasks = []

        def on_mission(m):
            fl.mission = m
            if operator is not None:
                tasks.append(asyncio.get_running_loop().create_task(operator(fl)))

        try:
            fl.res = await execute(prof, session, out_dir, on_mission=on_mission)
        finally:
            for t in tasks:
                t.cancel()
        fl.res.simulator = vehicle

    asyncio.run(go())
    return fl


async def at_mission_time(fl, t_m):
    """Sleep (on the flight's clock) until mission time ``t_m``."""
    while fl.mission is None or fl.mission.t_start is None:
        await fl.clock.sleep(0.05)
    await fl.clock.sleep_until(fl.mission.t_start + t_m)
