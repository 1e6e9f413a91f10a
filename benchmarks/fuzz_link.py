"""Fuzz throughput and survival at full size (fig. 4 of issue 7): 10^6 random bytes and
10^5 hostile frames into the app's Link (with the Vehicle facade) and into the simulator
(ArduSubVehicle.receive + advance), printing rates and what was dropped.

    python benchmarks/fuzz_link.py [--frames 100000] [--bytes 1000000]
"""

from __future__ import annotations

import argparse
import dataclasses
import logging
import math
import random
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from gcs.link import Link
from gcs.link.codec import Codec, mavlink
from gcs.link.transport import Transport
from gcs.vehicle import Vehicle
from tests.reliability.fuzzing import COMMANDS, FrameFuzzer, random_bytes


class _Clock:
    t = 0.0

    def now(self) -> float:
        return self.t

    def wall_epoch_s(self) -> float:
        return 0.0

    async def sleep_until(self, t: float) -> None:  # the gcs.clock.Clock protocol; never awaited here
        self.t = max(self.t, t)

    async def sleep(self, dt: float) -> None:
        self.t += dt


class _Null(Transport):
    def write(self, data: bytes) -> None:
        pass


def app_link(n_bytes: int, n_frames: int) -> None:
    clock = _Clock()
    link = Link(_Null(), clock, vehicle_sysid=1)
    veh = Vehicle(link, clock)
    junk = random_bytes(n_bytes, seed=1)
    t0 = time.perf_counter()
    for i in range(0, len(junk), 2048):
        link.feed(junk[i:i + 2048])
    dt_b = time.perf_counter() - t0
    bad = link.stats.bad_bytes
    fz = FrameFuzzer(seed=2)
    t0 = time.perf_counter()
    frames = [fz.frame() for _ in range(n_frames)]
    dt_gen = time.perf_counter() - t0
    rx0 = link.stats.rx
    t0 = time.perf_counter()
    for f in frames:
        clock.t += 1e-3
        link.feed(f)
    dt_f = time.perf_counter() - t0
    tm = veh.tm
    finite = all(math.isfinite(s.value) for s in tm.depth.values()) and (
        tm.attitude is None or all(math.isfinite(v) for v in dataclasses.astuple(tm.attitude.value)))
    print(f"app Link: {n_bytes} random bytes in {dt_b:.2f} s ({n_bytes / dt_b / 1e6:.1f} MB/s), {bad} counted bad; "
          f"{n_frames} hostile frames (generated in {dt_gen:.2f} s) fed in {dt_f:.2f} s "
          f"({n_frames / dt_f:.0f} frames/s): rx {link.stats.rx - rx0}, foreign {link.stats.foreign}, "
          f"reboots counted {veh.reboots}; telemetry kept finite: {finite}")


def simulator(n_bytes: int, n_frames: int) -> None:
    from sitl.ardusub import ArduSubVehicle

    v = ArduSubVehicle(seed=0)
    gcs = Codec(255, 190)
    v.advance(2.0)
    v.receive(gcs.encode(mavlink.MAVLink_command_long_message(1, 1, 400, 0, 1, 0, 0, 0, 0, 0, 0)))
    junk = random_bytes(n_bytes, seed=6)
    t0 = time.perf_counter()
    for i in range(0, len(junk), 8192):
        v.receive(junk[i:i + 8192])
        v.advance(0.01)
    dt_b = time.perf_counter() - t0
    fz = FrameFuzzer(seed=7, sysids=(255,), names=COMMANDS, p_sysid=0.7)
    frames = [fz.frame() for _ in range(n_frames)]
    pwm_lo, pwm_hi = 1e9, -1e9
    t0 = time.perf_counter()
    for k, f in enumerate(frames):
        v.receive(f)
        if k % 10 == 9:
            v.advance(0.01)
            p = np.asarray(v.sim.pwm_us, dtype=float)
            pwm_lo, pwm_hi = min(pwm_lo, p.min()), max(pwm_hi, p.max())
            v.read_outgoing(0)
    dt_f = time.perf_counter() - t0
    print(f"simulator: {n_bytes} random bytes in {dt_b:.2f} s; {n_frames} hostile command frames "
          f"({fz.counts['wrong_sysid']} wrong sysid) in {dt_f:.2f} s ({n_frames / dt_f:.0f} frames/s, "
          f"{n_frames // 10 * 0.01:.0f} s simulated); stats {v.stats}; pwm {pwm_lo:.0f}..{pwm_hi:.0f} us; "
          f"depth {v.sim.depth_m:.3f} m finite: {math.isfinite(v.sim.depth_m)}")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--frames", type=int, default=100_000)
    ap.add_argument("--bytes", type=int, default=1_000_000)
    a = ap.parse_args()
    random.seed(0)
    logging.getLogger("gcs.link.link").setLevel(logging.ERROR)  # one warning per foreign GCS sysid
    app_link(a.bytes, a.frames)
    simulator(a.bytes, a.frames)


if __name__ == "__main__":
    main()
