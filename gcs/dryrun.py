"""The in-process simulator as just another transport, and the clock that drives it.

The app and the simulated vehicle exchange real MAVLink 2 bytes: :class:`SimTransport`
hands our frames to :meth:`sitl.ardusub.ArduSubVehicle.receive`, and :class:`SimClock`
advances the vehicle in small steps of simulated time, delivering what it sends as it is
produced. Simulated time moves only when the app sleeps, so a mission runs as fast as the
CPU allows, deterministically for a given seed. :func:`sim_params` is how a profile's
``sim`` section becomes the simulator's parameters.
"""

from __future__ import annotations

import asyncio
import contextlib
import heapq
import time
from collections.abc import Callable, Sequence
from typing import Protocol

from gcs.link.transport import OnData, Transport
from gcs.profile import SimConfig
from sitl.params import EnvParams, SensorParams, ThrusterParams, VehicleParams


def sim_params(sim: SimConfig) -> tuple[VehicleParams, ThrusterParams, EnvParams, SensorParams]:
    """The simulator's parameters for a profile's ``sim`` section.

    ``sim.vehicle`` already is the simulator's :class:`~sitl.params.VehicleParams` (the profile
    is validated by the simulator's own types), so nothing here can fail on profile content.
    """
    env = EnvParams(floor_depth_m=sim.floor_depth_m, current_ned_m_s=sim.current_ned_mps,
                    current_gm_sigma_m_s=(sim.current_sigma_mps,) * 3)
    return sim.vehicle, sim.thrusters, env, sim.sensors  # the profile put battery_v and depth_noise_m in


class SimulatedVehicle(Protocol):
    """What the clock and the transport need of :class:`sitl.ardusub.ArduSubVehicle`."""

    def add_link(self) -> int: ...

    def receive(self, data: bytes, link: int = 0) -> None: ...

    def read_outgoing(self, link: int = 0) -> bytes: ...

    def advance(self, dt: float) -> None: ...


class SimTransport(Transport):
    """The app's side of an in-process link to a simulated vehicle (real MAVLink bytes)."""

    clock_driven = True

    def __init__(self, vehicle: SimulatedVehicle, link_id: int | None = None) -> None:
        super().__init__()
        self.vehicle = vehicle
        self.link_id = vehicle.add_link() if link_id is None else link_id
        self.description = f"in-process simulator (link {self.link_id})"
        self.on_data: OnData | None = None
        #: optional hook to alter outgoing bytes (fault injection): f(bytes) -> bytes
        self.tx_filter: Callable[[bytes], bytes] | None = None

    async def open(self, on_data: OnData) -> None:
        self.on_data = on_data
        self.connected = True

    def write(self, data: bytes) -> None:
        if self.tx_filter is not None:
            data = self.tx_filter(data)
            if not data:
                return
        self.vehicle.receive(data, self.link_id)

    def deliver(self) -> None:
        """Hand what the vehicle queued for this link to the app."""
        data = self.vehicle.read_outgoing(self.link_id)
        if data and self.on_data is not None:
            self.on_data(data)


class _Vehicles:
    """One or several simulated vehicles advanced together (a fleet shares one clock)."""

    vehicles: list[SimulatedVehicle]

    @property
    def vehicle(self) -> SimulatedVehicle:
        """The first (or only) vehicle."""
        return self.vehicles[0]

    @vehicle.setter
    def vehicle(self, v: SimulatedVehicle) -> None:
        self.vehicles[0] = v

    def _advance(self, dt: float) -> None:
        for v in self.vehicles:
            v.advance(dt)


class SimClock(_Vehicles):
    """Simulated time for the lock-step dry run: a tiny discrete-event scheduler.

    Every coroutine that sleeps registers a wake-up time; one driver advances the vehicle
    to the earliest of them in ``step_s`` slices (delivering what the vehicle sends after
    each slice), wakes that sleeper, lets it run until it sleeps again, and repeats.
    Several tasks (control loop, GCS heartbeat, command waits) can therefore sleep at once
    without advancing the simulator twice. Time stands still while nobody sleeps.

    Parameters
    ----------
    vehicle : sitl.ardusub.ArduSubVehicle or list of them
        Several vehicles (a fleet) advance together on the one clock.
    step_s : float
        Slice of simulated time (s); 5 ms keeps message timing realistic at 10-100 Hz loops.
    """

    #: time moves only when someone sleeps (no real-time deadlines)
    lock_step = True

    def __init__(self, vehicle: SimulatedVehicle | Sequence[SimulatedVehicle], step_s: float = 0.005) -> None:
        self.vehicles = list(vehicle) if isinstance(vehicle, Sequence) else [vehicle]
        self.step_s = step_s
        self.transports: list[Transport] = []
        self._t = 0.0
        self._epoch = time.time()
        self._waiters: list[tuple[float, int, asyncio.Future]] = []
        self._seq = 0
        self._driver: asyncio.Task | None = None
        self._woken = False

    def now(self) -> float:
        return self._t

    def wake(self) -> None:
        self._woken = True  # the driver stops at the end of this slice and lets the task run

    def wall_epoch_s(self) -> float:
        return self._epoch

    def attach(self, transport: Transport) -> Transport:
        self.transports.append(transport)
        return transport

    async def sleep_until(self, t: float) -> None:
        loop = asyncio.get_running_loop()
        fut = loop.create_future()
        self._seq += 1
        heapq.heappush(self._waiters, (max(t, self._t), self._seq, fut))
        if self._driver is None or self._driver.done():
            self._driver = loop.create_task(self._drive(), name="sim-clock")
        try:
            await fut
        except asyncio.CancelledError:
            # Leave the heap entry; the driver skips cancelled futures.
            raise

    async def sleep(self, dt: float) -> None:
        await self.sleep_until(self._t + dt)

    async def _settle(self) -> None:
        # Let woken coroutines run up to their next sleep before time moves on.
        for _ in range(4):
            await asyncio.sleep(0)

    async def _drive(self) -> None:
        await self._settle()
        while self._waiters:
            if self._waiters[0][2].done():  # cancelled sleeper: time need not go there
                heapq.heappop(self._waiters)
                continue
            t_wake = self._waiters[0][0]
            self._woken = False
            while self._t < t_wake - 1e-12 and not self._woken:
                dt = min(self.step_s, t_wake - self._t)
                self._advance(dt)
                self._t += dt
                for tr in self.transports:
                    tr.deliver()
            while self._waiters and self._waiters[0][0] <= self._t + 1e-12:
                _, _, fut = heapq.heappop(self._waiters)
                if not fut.done():
                    fut.set_result(None)
            await self._settle()


class RealTimeSimClock(_Vehicles):
    """Wall-clock time for the embedded simulator (``gcs tui --sitl``, ``gcs sitl``-like use).

    A background task advances the vehicle at ``speedup`` times real time in ``step_s``
    slices and delivers its output; sleepers wait on asyncio's clock. Call :meth:`start`
    from inside the running loop and :meth:`stop` when done.
    """

    def __init__(self, vehicle: SimulatedVehicle | Sequence[SimulatedVehicle], speedup: float = 1.0,
                 step_s: float = 0.01) -> None:
        if not speedup > 0:
            raise ValueError(f"speedup must be > 0, got {speedup}")
        self.vehicles = list(vehicle) if isinstance(vehicle, Sequence) else [vehicle]
        self.speedup = float(speedup)
        self.step_s = step_s
        self.transports: list[Transport] = []
        self._t0 = time.monotonic()
        self._epoch = time.time()
        self._task: asyncio.Task | None = None

    def attach(self, transport: Transport) -> Transport:
        self.transports.append(transport)
        return transport

    def now(self) -> float:
        return (time.monotonic() - self._t0) * self.speedup

    def wall_epoch_s(self) -> float:
        return self._epoch

    def wake(self) -> None:
        pass  # real time: the event loop runs woken tasks as soon as the callback returns

    async def sleep_until(self, t: float) -> None:
        delay = (t - self.now()) / self.speedup
        await asyncio.sleep(max(0.0, delay))

    async def sleep(self, dt: float) -> None:
        await self.sleep_until(self.now() + dt)

    def start(self) -> None:
        if self._task is None:
            self._task = asyncio.get_running_loop().create_task(self._run(), name="sim-realtime")

    async def stop(self) -> None:
        if self._task is not None:
            self._task.cancel()
            with contextlib.suppress(asyncio.CancelledError):
                await self._task
            self._task = None

    async def _run(self) -> None:
        sim_t = 0.0
        while True:
            target = self.now()
            while sim_t < target:
                dt = min(self.step_s, target - sim_t)
                self._advance(dt)
                sim_t += dt
                for tr in self.transports:
                    tr.deliver()
            await asyncio.sleep(self.step_s / self.speedup)
