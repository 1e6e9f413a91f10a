"""Fleet load: N embedded vehicles at 50 Hz each, one process, real time.

Prints the process's CPU use as a fraction of one core, split into the simulator's share
(time inside the vehicles' advance) and the app's (everything else: N control loops,
MAVLink encode/decode, logs), and each vehicle's deadline misses. Target: 10 vehicles at
50 Hz under one core with no deadline misses from the shared loop.

    python benchmarks/fleet_load.py [N] [duration_s]
"""

from __future__ import annotations

import asyncio
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

from gcs.profile import Profile, load_profile
from gcs.runtime import fleet as fleet_mod
from gcs.runtime.fleet import run_fleet

ROOT = Path(__file__).resolve().parents[1]


def main() -> None:
    n = int(sys.argv[1]) if len(sys.argv) > 1 else 10
    duration = float(sys.argv[2]) if len(sys.argv) > 2 else 15.0
    base = load_profile(ROOT / "profiles" / "tuned-smcft-50hz.yaml",
                        overrides={"mission.duration_s": duration, "controller.t_b_s": min(5.0, duration)})
    profiles = [load_profile(ROOT / "profiles" / "tuned-smcft-50hz.yaml",
                             overrides={"mission.duration_s": duration, "controller.t_b_s": min(5.0, duration),
                                        "sim.initial_depth_m": 0.1 + 0.8 * i / max(1, n - 1), "sim.seed": i})
                for i in range(n)]
    sim_s = [0.0]
    orig = fleet_mod.make_simulator

    def timed_sim(profile: Profile, seed: int | None = None, sysid: int = 1) -> Any:
        v = orig(profile, seed, sysid)
        adv = v.advance

        def advance(dt: float) -> None:
            t = time.process_time()
            adv(dt)
            sim_s[0] += time.process_time() - t

        v.advance = advance
        return v

    fleet_mod.make_simulator = timed_sim
    with tempfile.TemporaryDirectory() as out:
        wall0, cpu0 = time.perf_counter(), time.process_time()
        res = asyncio.run(run_fleet(profiles, out, realtime=True))
        wall, cpu = time.perf_counter() - wall0, time.process_time() - cpu0
    misses = [r.metrics["loop"]["deadline_misses"] for r in res.runs]
    steps = [r.metrics["loop"]["steps"] for r in res.runs]
    lat = [r.metrics["loop"]["latency_ms_p99"] for r in res.runs]
    print(f"fleet of {n} at {base.loop.rate_hz:g} Hz, {duration:g} s missions (real time, one process), "
          f"wall {wall:.1f} s")
    print(f"  CPU: {cpu / wall:.2f} of one core in all = simulator {sim_s[0] / wall:.2f} "
          f"+ app {(cpu - sim_s[0]) / wall:.2f}")
    print(f"  steps per vehicle: {min(steps)}..{max(steps)} (expected {int(duration * base.loop.rate_hz) + 1}); "
          f"deadline misses per vehicle: {misses}; latency p99 {max(lat):.1f} ms (worst vehicle)")
    when = sorted(t for r in res.runs for t in r.mission.stats.miss_times_s)
    print(f"  misses at mission times (s): {when}")
    print(f"  convergence spread: depth {res.summary['depth_convergence_spread_s']} s, "
          f"heading {res.summary['yaw_convergence_spread_s']} s")


if __name__ == "__main__":
    main()
