"""Figure 4: garbage and hostile frames into the app's link and into the simulator → no crash,
no command derived from a non-finite value, counters show what was dropped.

Sizes here: 10^6 random bytes and 10^5 hostile frames into ``gcs.link.Link.feed``; 10^6
random bytes and 10^4 hostile frames into ``ArduSubVehicle.receive`` + ``advance``
(10^5 of them in ``benchmarks/fuzz_link.py``)."""

import dataclasses
import math
import random

import numpy as np

from gcs.link import Link
from gcs.link.codec import Codec, mavlink
from gcs.link.transport import Transport
from gcs.vehicle import Vehicle

from .conftest import fly_sim, frames_of
from .fuzzing import COMMANDS, FrameFuzzer, random_bytes


class _Clock:
    t = 0.0

    def now(self):
        return self.t

    def wall_epoch_s(self):
        return 0.0


class _Null(Transport):
    description = "null"

    def write(self, data):
        pass


def _finite(v):
    if dataclasses.is_dataclass(v):  # a typed sample (Attitude, ...): every field
        v = dataclasses.astuple(v)
    return all(math.isfinite(x) for x in (v if isinstance(v, tuple) else (v,)))


def _chunks(data, rng, max_len=2048):
    i = 0
    while i < len(data):
        n = rng.randint(1, max_len)
        yield data[i:i + n]
        i += n


def test_app_link_survives_random_bytes_and_hostile_frames():
    clock = _Clock()
    link = Link(_Null(), clock, vehicle_sysid=1)
    veh = Vehicle(link, clock)
    rng = random.Random(0)
    junk = random_bytes(10**6, seed=1)
    for chunk in _chunks(junk, rng):
        clock.t += 0.001
        link.feed(chunk)
    st = link.stats
    bad_after_junk, rx_after_junk = st.bad_bytes, st.rx
    fz = FrameFuzzer(seed=2, sysids=(1,))
    frames = [fz.frame() for _ in range(10**5)]
    blob = b"".join(frames)
    for chunk in _chunks(blob, rng, 4096):
        clock.t += 0.001
        link.feed(chunk)
    tm = veh.tm
    print(f"\nFIG 4 app link: 10^6 random bytes -> {bad_after_junk} counted bad, {rx_after_junk} accepted; "
          f"10^5 hostile frames ({fz.counts['wrong_sysid']} wrong sysid, {fz.counts['hostile_floats']} hostile "
          f"floats) -> rx {st.rx - rx_after_junk}, foreign {st.foreign}, bad bytes {st.bad_bytes - bad_after_junk}; "
          f"vehicle saw {tm.heartbeats} heartbeats, reboots counted {veh.reboots}")
    assert bad_after_junk > 0.9 * 10**6
    assert st.foreign >= 0.9 * fz.counts["wrong_sysid"]
    assert st.rx > 0.7 * 10**5
    # what the app keeps to control with is finite, whatever came in
    if tm.attitude is not None:
        assert _finite(tm.attitude.value)
    for name, s in tm.depth.items():
        assert _finite(s.value), (name, s.value)
    if tm.pilot_gain is not None:
        assert math.isfinite(tm.pilot_gain.value) and tm.pilot_gain.value > 0


def test_a_hostile_ground_pressure_parameter_cannot_make_depth_non_finite():
    clock = _Clock()
    link = Link(_Null(), clock, vehicle_sysid=1)
    veh = Vehicle(link, clock)
    c = Codec(1, 1)
    bad = []
    for gnd in (math.inf, -math.inf, math.nan, 0.0, -1e5):
        link.feed(c.encode(mavlink.MAVLink_param_value_message(b"BARO2_GND_PRESS", gnd, 9, 1000, 5)))
        link.feed(c.encode(mavlink.MAVLink_scaled_pressure2_message(1000, 1050.0, 0.0, 2000)))
        d = veh.depth("scaled_pressure2")
        if d is not None and not math.isfinite(d.value):
            bad.append((gnd, d.value))
    print(f"\nFIG 4 PARAM_VALUE BARO2_GND_PRESS hostile values -> non-finite depth samples: {bad}")
    assert not bad


def test_dry_run_with_hostile_telemetry_sends_only_finite_in_range_commands(profile):
    # a vehicle with positioning, so that LOCAL_POSITION_NED is sent and can be made hostile too
    # (a stock vehicle sends none; the tuned profile's depth is SCALED_PRESSURE2, hostile below)
    prof = profile(mission__duration_s=12.0, sim__positioning=True)
    rng = random.Random(3)
    vcodec = Codec(1, 1)  # the vehicle's identity, so the app takes these frames as real
    foreign = FrameFuzzer(seed=4, sysids=(77,), p_sysid=1.0)
    counts = {"nan_attitude": 0, "inf_pressure": 0, "nan_position": 0, "inf_gain": 0, "garbage": 0, "foreign": 0}

    boot_ms = [0]

    def hook(clock, mission, data):
        out = []
        for msg, raw in frames_of(data):
            t = msg.get_type()
            boot_ms[0] = getattr(msg, "time_boot_ms", boot_ms[0])
            if t == "ATTITUDE" and rng.random() < 0.2:
                counts["nan_attitude"] += 1
                raw = vcodec.encode(mavlink.MAVLink_attitude_message(
                    msg.time_boot_ms, math.nan, msg.pitch, math.nan, math.inf, msg.pitchspeed, -math.inf))
            elif t == "SCALED_PRESSURE2" and rng.random() < 0.3:
                counts["inf_pressure"] += 1
                raw = vcodec.encode(mavlink.MAVLink_scaled_pressure2_message(
                    msg.time_boot_ms, math.inf, math.nan, msg.temperature))
            elif t == "LOCAL_POSITION_NED" and rng.random() < 0.2:
                counts["nan_position"] += 1
                raw = vcodec.encode(mavlink.MAVLink_local_position_ned_message(
                    msg.time_boot_ms, msg.x, msg.y, math.nan, msg.vx, msg.vy, math.inf))
            out.append(raw)
        if rng.random() < 0.05:
            counts["inf_gain"] += 1
            out.append(vcodec.encode(mavlink.MAVLink_named_value_float_message(boot_ms[0], b"PilotGain", math.inf)))
        if rng.random() < 0.1:
            counts["garbage"] += 1
            out.append(rng.randbytes(rng.randint(1, 300)))
        if rng.random() < 0.1:
            counts["foreign"] += 1
            out.append(foreign.frame())
        return b"".join(out)

    fl = fly_sim(prof, rx_hook=hook)
    mcs = fl.manual_controls()
    coef = np.array(fl.mission.history["coef"])
    link = fl.res.metrics["link"]
    ok = [(-32768 <= mc.x <= 32767 and -32768 <= mc.y <= 32767 and -32768 <= mc.z <= 32767
           and -32768 <= mc.r <= 32767 and abs(mc.s) <= 400 and abs(mc.t) <= 400) for _, mc in mcs]
    gains = {round(fl.mission.vehicle.pilot_gain(-1.0), 6)}
    print(f"\nFIG 4 dry run with hostile telemetry: injected {counts}; link bad_bytes {link['bad_bytes']}, "
          f"foreign {link['foreign']}; {len(mcs)} MANUAL_CONTROL sent, all in range: {all(ok)}; "
          f"coefficients finite: {bool(np.isfinite(coef).all())}; pilot gain kept {gains}; "
          f"depth metrics {fl.res.metrics['axes']['depth']}; end {fl.res.reason!r}; "
          f"events {fl.res.metrics['safety_events'][:6]}")
    assert min(counts.values()) > 0
    assert len(mcs) >= fl.mission.stats.steps and all(ok)
    assert np.isfinite(coef).all()
    # garbage just before a foreign frame can swallow it (a stray 0xFD with a long length)
    assert link["bad_bytes"] > 0 and link["foreign"] >= 0.5 * counts["foreign"]
    assert all(math.isfinite(g) and g > 0 for g in gains)
    assert fl.res.reason == "mission complete"


def test_simulator_survives_random_bytes_and_hostile_commands():
    from sitl.ardusub import ArduSubVehicle

    v = ArduSubVehicle(seed=0)
    gcs = Codec(255, 190)
    v.advance(2.0)  # past the boot-time arming refusal
    v.receive(gcs.encode(mavlink.MAVLink_heartbeat_message(6, 8, 0, 0, 4, 3)))
    v.receive(gcs.encode(mavlink.MAVLink_command_long_message(1, 1, 400, 0, 1, 0, 0, 0, 0, 0, 0)))
    assert v.armed
    rng = random.Random(5)
    junk = random_bytes(10**6, seed=6)
    for chunk in _chunks(junk, rng, 8192):
        v.receive(chunk)
        v.advance(0.01)
    bad = v.stats["bad_bytes"]
    fz = FrameFuzzer(seed=7, sysids=(255,), names=COMMANDS, p_sysid=0.7)
    pwm_seen = []
    n = 10**4
    for k in range(n):
        v.receive(fz.frame())
        if k % 10 == 9:
            v.advance(0.01)
            pwm_seen.append(np.asarray(v.sim.pwm_us, dtype=float))
            v.read_outgoing(0)
    v.advance(1.0)
    out = v.read_outgoing(0)
    pwm = np.array(pwm_seen)
    types = {m.get_type() for m, _ in frames_of(out)}
    state = [v.sim.depth_m, *np.asarray(v.sim.pwm_us, dtype=float)]
    print(f"\nFIG 4 simulator: 10^6 random bytes -> {bad} bad bytes; 10^4 hostile command frames "
          f"({fz.counts['wrong_sysid']} wrong sysid) -> stats {v.stats}; pwm range "
          f"{pwm.min():.0f}..{pwm.max():.0f} us; depth {v.sim.depth_m:.3f} m; armed {v.armed}, mode {v.mode}; "
          f"still streaming {sorted(types)[:6]}...")
    assert bad > 0.9 * 10**6
    assert all(math.isfinite(x) for x in state)
    assert pwm.min() >= 1100 and pwm.max() <= 1900
    assert "HEARTBEAT" in types
    assert v.stats["ignored_foreign"] + v.stats["not_for_us"] > 0
