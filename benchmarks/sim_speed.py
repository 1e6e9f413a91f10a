"""Simulator speed: physics substeps per second and the real-time factor of physics alone.

Run: ``python benchmarks/sim_speed.py``. Prints figures; asserts nothing (timings on a
shared machine are noisy). The MAVLink part of the simulator is measured by a separate
function added beside these; ``physics_steps_per_second()`` is the physics figure it can
reuse.
"""

from __future__ import annotations

import math
import time

from sitl.model import BlueROV2Sim


def _mission_sim(physics_rate_hz: float) -> BlueROV2Sim:
    sim = BlueROV2Sim(initial_depth_m=0.5, physics_rate_hz=physics_rate_hz, seed=1)
    sim.set_pwm([1550, 1450, 1450, 1550, 1400, 1400])
    return sim


def physics_mission_cpu_s(mission_s: float = 60.0, caller_rate_hz: float = 50.0,
                          physics_rate_hz: float = 200.0, repeats: int = 3) -> float:
    """Best-of-``repeats`` CPU time (s) to simulate ``mission_s`` stepped at ``caller_rate_hz``.

    PWMs change at the caller's rate (as a controller would set them), so the thruster
    table look-up is included.
    """
    best = math.inf
    n = int(round(mission_s * caller_rate_hz))
    dt = 1.0 / caller_rate_hz
    for _ in range(repeats):
        sim = _mission_sim(physics_rate_hz)
        t0 = time.process_time()
        for k in range(n):
            s = math.sin(0.3 * k * dt)
            sim.set_pwm([1500 + 200 * s, 1500 - 200 * s, 1500 + 150 * s, 1500 - 150 * s, 1400, 1400])
            sim.step(dt)
        best = min(best, time.process_time() - t0)
    return best


def physics_steps_per_second(physics_rate_hz: float = 200.0, mission_s: float = 60.0,
                             caller_rate_hz: float = 50.0) -> float:
    """Physics substeps (RK4 + thrusters + sensors) simulated per CPU second."""
    cpu_s = physics_mission_cpu_s(mission_s, caller_rate_hz, physics_rate_hz)
    return mission_s * physics_rate_hz / cpu_s


def main() -> None:
    for rate in (400.0, 200.0):
        cpu_s = physics_mission_cpu_s(60.0, 50.0, rate)
        print(f"physics {rate:.0f} Hz RK4: 60 s mission stepped at 50 Hz in {cpu_s:.3f} s CPU -> "
              f"{60.0 * rate / cpu_s:,.0f} steps/s, {1e6 * cpu_s / (60.0 * rate):.1f} us/step, "
              f"real-time factor {60.0 / cpu_s:.0f}x")


if __name__ == "__main__":
    main()
