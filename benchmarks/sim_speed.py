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


def mavlink_mission_realtime_factor(mission_s: float = 60.0, gcs_rate_hz: float = 10.0,
                                    repeats: int = 3) -> tuple[float, dict]:
    """Lock-step real-time factor of a mission with MAVLink bytes in the loop.

    A fake GCS at ``gcs_rate_hz`` encodes MANUAL_CONTROL + HEARTBEAT, the ArduSub vehicle
    (``sitl.ardusub``) decodes them, runs its 100 Hz loop and the physics, streams its
    default telemetry, and the GCS decodes every frame. Best of ``repeats``.

    Returns
    -------
    factor : float
        Simulated seconds per CPU second.
    info : dict
        ``frames`` decoded by the GCS, ``cpu_s`` of the best run.
    """
    from gcs.link.codec import Codec, mavlink
    from sitl.ardusub import ArduSubVehicle

    best, frames = math.inf, 0
    n = int(round(mission_s * gcs_rate_hz))
    dt = 1.0 / gcs_rate_hz
    for _ in range(repeats):
        vehicle = ArduSubVehicle(BlueROV2Sim(initial_depth_m=1.0, seed=1), seed=1,
                                 params={"ARMING_CHECK": 0})
        tx, rx = Codec(255, 190), Codec(255, 190)
        hb = mavlink.MAVLink_heartbeat_message(mavlink.MAV_TYPE_GCS, mavlink.MAV_AUTOPILOT_INVALID,
                                               0, 0, 0, 3)
        vehicle.receive(tx.encode(mavlink.MAVLink_command_long_message(
            1, 1, mavlink.MAV_CMD_COMPONENT_ARM_DISARM, 0, 1, 0, 0, 0, 0, 0, 0)))
        vehicle.receive(tx.encode(mavlink.MAVLink_command_long_message(
            1, 1, mavlink.MAV_CMD_DO_SET_MODE, 0, 1, 2, 0, 0, 0, 0, 0)))  # ALT_HOLD: most work
        count = 0
        t0 = time.process_time()
        for k in range(n):
            s = math.sin(0.3 * k * dt)
            data = tx.encode(mavlink.MAVLink_manual_control_message(
                1, int(300 * s), 0, int(500 + 300 * s), int(200 * s), 0))
            if k % int(gcs_rate_hz) == 0:
                data += tx.encode(hb)
            vehicle.receive(data)
            vehicle.advance(dt)
            count += len(rx.decode(vehicle.read_outgoing()))
        cpu = time.process_time() - t0
        if cpu < best:
            best, frames = cpu, count
    return mission_s / best, {"frames": frames, "cpu_s": best}


def main() -> None:
    for rate in (400.0, 200.0):
        cpu_s = physics_mission_cpu_s(60.0, 50.0, rate)
        print(f"physics {rate:.0f} Hz RK4: 60 s mission stepped at 50 Hz in {cpu_s:.3f} s CPU -> "
              f"{60.0 * rate / cpu_s:,.0f} steps/s, {1e6 * cpu_s / (60.0 * rate):.1f} us/step, "
              f"real-time factor {60.0 / cpu_s:.0f}x")
    factor, info = mavlink_mission_realtime_factor()
    print(f"ArduSub + MAVLink lock-step: 60 s mission (GCS 10 Hz MANUAL_CONTROL + heartbeat, "
          f"default streams, {info['frames']} frames decoded) in {info['cpu_s']:.3f} s CPU -> "
          f"real-time factor {factor:.0f}x (target >= 50x)")


if __name__ == "__main__":
    main()
