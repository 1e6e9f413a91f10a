"""Simulator speed: physics substeps per second and the real-time factor of physics alone;
and the simulated vehicle *at* speed (issue 22 item 7).

Run: ``python benchmarks/sim_speed.py``. Prints figures; asserts nothing (timings on a
shared machine are noisy). The MAVLink part of the simulator is measured by a separate
function added beside these; ``physics_steps_per_second()`` is the physics figure it can
reuse. ``python benchmarks/sim_speed.py manoeuvre`` prints instead the figures of full stick
forward for 15 s, then full sway for 10 s (:func:`full_stick_figures`), for the original
model (full C_A, Wu's surge/sway drag) and the present one, open loop and through the
simulated ArduSub (MANUAL_CONTROL x = 1000 / y = 1000 at pilot gain 1, MANUAL and ALT_HOLD).
"""

from __future__ import annotations

import dataclasses
import math
import sys
import time

from sitl.model import BlueROV2Sim
from sitl.params import VehicleParams
from sitl.thrusters import ardusub_mix, outputs_to_pwm

#: The model before issue 22 item 7: the full potential-flow C_A and Wu's surge/sway drag.
ORIGINAL_VEHICLE = VehicleParams(roll_pitch_munk_scale=1.0,
                                 quadratic_damping=(-18.18, -21.66, -36.99, -1.55, -1.55, -1.55))
_LEGS = ((1.0, 0.0, 15.0), (0.0, 1.0, 10.0))  # (forward, lateral, seconds): surge, then sway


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


def full_stick_figures(vehicle: VehicleParams, mode: str | None = None, transient_s: float = 3.0) -> list[dict]:
    """Full forward for 15 s, then full lateral for 10 s, from rest at 20 m.

    ``mode`` None drives the sim's mixing directly (open loop); "MANUAL" or "ALT_HOLD" sends
    MANUAL_CONTROL (x or y = 1000, z = 500) at 10 Hz to the simulated ArduSub at pilot gain 1.
    Per leg: top and final speed (m/s), max |pitch| and |roll| (deg) over the leg and after its
    first ``transient_s`` seconds, the depth change (m) and the thrusters' supply at its end (V).
    """
    sim = BlueROV2Sim(vehicle=vehicle, initial_depth_m=20.0, seed=1)
    step, send = _driver(sim, mode)
    legs = []
    for forward, lateral, seconds in _LEGS:
        send(forward, lateral)
        t0, z0 = sim.time_s, sim.depth_m
        f = {"leg": "surge" if forward else "sway", "top": 0.0, "pitch": 0.0, "roll": 0.0,
             "pitch_late": 0.0, "roll_late": 0.0}
        while sim.time_s < t0 + seconds - 1e-9:
            step()
            roll, pitch = (abs(math.degrees(a)) for a in sim.eta[3:5])
            f["top"] = max(f["top"], math.hypot(*sim.nu[:3]))
            f["pitch"], f["roll"] = max(f["pitch"], pitch), max(f["roll"], roll)
            if sim.time_s - t0 > transient_s:
                f["pitch_late"], f["roll_late"] = max(f["pitch_late"], pitch), max(f["roll_late"], roll)
        f["final"] = float(sim.nu[0] if forward else sim.nu[1])
        f["dz"] = sim.depth_m - z0
        f["supply_v"] = sim.thruster_bank.supply_v  # the pack's sag through the simulated ArduSub
        legs.append(f)
    return legs


def _driver(sim: BlueROV2Sim, mode: str | None):
    """(step, send): advance 0.1 s; hold a forward/lateral demand (directly or over MAVLink)."""
    if mode is None:
        def send(forward: float, lateral: float) -> None:
            sim.set_pwm(outputs_to_pwm(ardusub_mix(0.0, 0.0, 0.0, 0.0, forward, lateral)))
        return (lambda: sim.step(0.1)), send
    from gcs.link.codec import Codec, mavlink
    from sitl.ardusub import ArduSubVehicle
    from sitl.ardusub.modes import Mode

    vehicle = ArduSubVehicle(sim, seed=1, boot_elapsed_s=60.0,
                             params={"ARMING_CHECK": 0, "JS_GAIN_DEFAULT": 1.0, "JS_GAIN_MAX": 1.0})
    tx = Codec(255, 190)
    vehicle.receive(tx.encode(mavlink.MAVLink_command_long_message(
        1, 1, mavlink.MAV_CMD_COMPONENT_ARM_DISARM, 0, 1, 0, 0, 0, 0, 0, 0)))
    vehicle.receive(tx.encode(mavlink.MAVLink_command_long_message(
        1, 1, mavlink.MAV_CMD_DO_SET_MODE, 0, 1, getattr(Mode, mode), 0, 0, 0, 0, 0)))
    held = [0, 0]

    def step() -> None:
        vehicle.receive(tx.encode(mavlink.MAVLink_manual_control_message(1, held[0], held[1], 500, 0, 0))
                        + tx.encode(mavlink.MAVLink_heartbeat_message(6, 8, 0, 0, 0, 3)))
        vehicle.advance(0.1)
        vehicle.read_outgoing()

    def send(forward: float, lateral: float) -> None:
        held[:] = [int(1000 * forward), int(1000 * lateral)]
    return step, send


def _print_manoeuvre() -> None:
    runs = [("original model, open loop", ORIGINAL_VEHICLE, None),
            ("present model, open loop", VehicleParams(), None),
            ("present model, ArduSub MANUAL", VehicleParams(), "MANUAL"),
            ("present model, ArduSub ALT_HOLD", VehicleParams(), "ALT_HOLD"),
            ("present drag, full C_A", dataclasses.replace(VehicleParams(), roll_pitch_munk_scale=1.0), None)]
    for name, vp, mode in runs:
        print(name)
        for f in full_stick_figures(vp, mode):
            print(f"  {f['leg']:5s}: top {f['top']:.2f} m/s, final {f['final']:+.2f} m/s; max |pitch| "
                  f"{f['pitch']:.1f} deg ({f['pitch_late']:.1f} after 3 s), max |roll| {f['roll']:.1f} deg "
                  f"({f['roll_late']:.1f} after 3 s); depth change {f['dz']:+.2f} m; "
                  f"thrusters at {f['supply_v']:.1f} V")


def main() -> None:
    if sys.argv[1:] == ["manoeuvre"]:
        _print_manoeuvre()
        return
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
