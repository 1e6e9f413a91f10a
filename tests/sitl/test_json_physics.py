"""ArduPilot SITL JSON backend, pure parts: the servo packet, the specific force, the
reply's format as SIM_JSON reads it, and the frame sequencing (no sockets here; the UDP
exchange is in test_json_physics_udp.py).

Servo packets are packed by hand with ``struct.pack`` from the documented layout, not
with the module's own encoder, so the parser is checked against the format itself.
"""

from __future__ import annotations

import json
import math
import re
import struct

import numpy as np
import pytest
from numpy.testing import assert_allclose

from sitl.firmware_battery import firmware_battery_v
from sitl.json_physics import (
    SERVO_MAGIC_16,
    SERVO_MAGIC_32,
    JsonPhysics,
    ServoPacket,
    ServoPacketError,
    pack_servo_packet,
    parse_servo_packet,
    physics_rate_for,
    specific_force_body,
)
from sitl.model import BlueROV2Sim
from sitl.params import GRAVITY_M_S2, VehicleParams
from sitl.thrusters import load_t200_table

G = GRAVITY_M_S2


def _pkt16(count, pwm6=(1500,) * 6, rate=400, rest=(0,) * 10):
    return struct.pack("<HHI16H", 18458, rate, count, *pwm6, *rest)


# --- the servo packet ------------------------------------------------------------------

def test_parse_16_channel_packet_hand_packed():
    pwm = list(range(1100, 1900, 50))  # 16 distinct values
    data = struct.pack("<HHI16H", 18458, 400, 123456, *pwm)
    assert len(data) == 40
    assert parse_servo_packet(data) == ServoPacket(400, 123456, tuple(pwm))


def test_parse_32_channel_packet_hand_packed():
    pwm = [1000 + 10 * i for i in range(32)]
    data = struct.pack("<HHI32H", 29569, 1200, 2**32 - 1, *pwm)
    assert len(data) == 72
    pkt = parse_servo_packet(data)
    assert (pkt.frame_rate_hz, pkt.frame_count, pkt.pwm_us) == (1200, 2**32 - 1, tuple(pwm))


def test_packet_is_little_endian_as_written_by_x86_sitl():
    # magic 18458 = 0x481A, 400 Hz = 0x0190, frame 7; then SERVO1 = 1500 = 0x05DC
    data = bytes.fromhex("1a48" "9001" "07000000" "dc05") + bytes(30)
    pkt = parse_servo_packet(data)
    assert (pkt.frame_rate_hz, pkt.frame_count, pkt.pwm_us[0], pkt.pwm_us[1]) == (400, 7, 1500, 0)
    assert (SERVO_MAGIC_16, SERVO_MAGIC_32) == (18458, 29569)


def test_encoder_matches_hand_packing():
    pwm16 = [1500 + i for i in range(16)]
    pwm32 = [1400 + i for i in range(32)]
    assert pack_servo_packet(400, 9, pwm16) == struct.pack("<HHI16H", 18458, 400, 9, *pwm16)
    assert pack_servo_packet(50, 0, pwm32) == struct.pack("<HHI32H", 29569, 50, 0, *pwm32)
    with pytest.raises(ValueError, match="16 or 32"):
        pack_servo_packet(400, 0, [1500] * 8)


@pytest.mark.parametrize("data, why", [
    (b"", "0 bytes"),
    (b"hello", "5 bytes"),
    (struct.pack("<HHI16H", 18458, 400, 0, *[1500] * 16)[:-1], "39 bytes"),
    (struct.pack("<HHI16H", 18458, 400, 0, *[1500] * 16) + b"\0", "41 bytes"),
    (struct.pack("<HHI16H", 29569, 400, 0, *[1500] * 16), "magic 29569"),  # 32-ch magic, 16-ch size
    (struct.pack("<HHI32H", 18458, 400, 0, *[1500] * 32), "magic 18458"),
    (struct.pack("<HHI16H", 12345, 400, 0, *[1500] * 16), "magic 12345"),
    (struct.pack("<HHI16H", 18458, 0, 0, *[1500] * 16), "frame rate 0"),
])
def test_parser_rejects_what_is_not_a_servo_packet(data, why):
    with pytest.raises(ServoPacketError, match=why):
        parse_servo_packet(data)


# --- physics rate, specific force ---------------------------------------------------------

@pytest.mark.parametrize("frame_hz, physics_hz", [
    (400, 400), (1200, 1200), (300, 300), (200, 200), (50, 200), (150, 300), (199, 398), (1, 200),
])
def test_physics_rate_is_a_whole_multiple_of_the_frame_rate(frame_hz, physics_hz):
    assert physics_rate_for(frame_hz) == physics_hz


def test_specific_force_at_rest_level_rolled_pitched():
    zero = [0.0, 0.0, 0.0]
    assert_allclose(specific_force_body(zero, zero, 0.01, [0, 0, 1.0]), [0, 0, -G], atol=1e-12)
    # starboard down 90 deg: body y points down, the support pushes along -y
    assert_allclose(specific_force_body(zero, zero, 0.01, [math.pi / 2, 0, 0]), [0, -G, 0], atol=1e-12)
    # nose up 30 deg: the forward axis has an upward component, x reads +g sin(theta)
    th = math.radians(30)
    assert_allclose(specific_force_body(zero, zero, 0.01, [0, th, 0.3]),
                    [G * math.sin(th), 0, -G * math.cos(th)], atol=1e-12)


def test_specific_force_in_free_fall_is_zero():
    dt = 0.01
    assert_allclose(specific_force_body([0, 0, 1.0], [0, 0, 1.0 + G * dt], dt, [0.2, -0.1, 2.0]),
                    [0, 0, 0], atol=1e-12)


def test_specific_force_on_a_turn_has_the_centripetal_term():
    # surge u at constant yaw rate r: the body-axis form nu_dot + omega x v gives a_y = u r
    u, r, dt, psi0 = 1.2, 0.5, 1e-4, 0.7
    psi1 = psi0 + r * dt
    f = specific_force_body([u * math.cos(psi0), u * math.sin(psi0), 0],
                            [u * math.cos(psi1), u * math.sin(psi1), 0], dt, [0, 0, psi1])
    assert_allclose(f, [0.0, u * r, -G], atol=1e-4)


# --- the reply as SIM_JSON reads it --------------------------------------------------------

_NUM = r"(-?\d+(?:\.\d*)?(?:[eE][-+]?\d+)?)"


def _sim_json_value(text: str, section: str, key: str) -> str:
    """Emulate SIM_JSON::parse_sensors: strstr the section, skip it and one character,
    strstr the key (bare text), skip it and 2 characters ('":'); the value starts there."""
    p = text.find(section)
    assert p >= 0, section
    p += len(section) + 1
    p = text.find(key, p)
    assert p >= 0, key
    return text[p + len(key) + 2:]


def _sim_json_vector(text, section, key, n=3):
    rest = _sim_json_value(text, section, key)
    m = re.match(r"\[" + r"\s*,\s*".join([_NUM] * n) + r"\]", rest)  # sscanf("[%f, %f, %f]")
    assert m, (key, rest[:40])
    return [float(x) for x in m.groups()]


def test_reply_is_one_line_that_sim_json_parses():
    phys = JsonPhysics(initial_depth_m=2.0)
    for k in range(3):
        reply = phys.handle(_pkt16(k, (1600, 1400, 1550, 1450, 1700, 1300)))
    assert reply.startswith(b"\n") and reply.endswith(b"\n") and reply.count(b"\n") == 2
    text = reply.decode("ascii").strip("\n")
    state = json.loads(text)
    assert ": " not in text and ", " not in text  # compact: the value follows '"key":' at once
    ts = float(re.match(_NUM, _sim_json_value(text, "", "timestamp")).group(1))
    assert_allclose(ts, 3 / 400, rtol=0, atol=1e-15)
    for section, key, n in [("imu", "gyro", 3), ("imu", "accel_body", 3), ("", "position", 3),
                            ("", "attitude", 3), ("", "velocity", 3)]:
        want = state[section][key] if section else state[key]
        assert_allclose(_sim_json_vector(text, section, key, n), want, rtol=1e-15)
    assert set(state) == {"timestamp", "imu", "position", "attitude", "velocity", "battery"}


def test_reply_is_the_sim_state_in_ned():
    phys = JsonPhysics(initial_depth_m=1.0)
    for k in range(200):  # some forward, yaw and down thrust so every field is non-trivial
        reply = phys.handle(_pkt16(k, (1600, 1500, 1700, 1550, 1650, 1600)))
    state = json.loads(reply)
    sim = phys.sim
    eta, nu = sim.eta, sim.nu
    from sitl.rigid_body import rotation_matrix
    assert_allclose(state["position"], eta[:3], rtol=0, atol=1e-12)
    assert_allclose(state["attitude"], eta[3:], rtol=0, atol=1e-12)
    assert_allclose(state["imu"]["gyro"], nu[3:], rtol=0, atol=1e-12)
    assert_allclose(state["velocity"], rotation_matrix(*eta[3:]) @ nu[:3], rtol=0, atol=1e-12)
    assert abs(state["attitude"][2]) > 1e-3 and state["position"][2] > 1.0
    volts = firmware_battery_v(12.6, (1600, 1500, 1700, 1550, 1650, 1600))  # what the firmware reports
    assert_allclose(state["battery"]["voltage"], volts, rtol=1e-15)
    assert_allclose(state["battery"]["current"], np.sum(sim.power_w) / volts, rtol=1e-12)


def test_the_thrusters_see_the_voltage_the_firmware_reports():
    """ArduSub's SITL reports SIM_BATT_VOLTAGE - 0.5 V per motor at full command
    (SITL_State_common.cpp): 12.6 V at neutral, and the T200s here are driven at that voltage,
    not at the 14.8 V of the physics' default parameters."""
    pwm = (1700, 1300, 1700, 1300, 1500, 1500)
    assert firmware_battery_v(12.6, pwm) == pytest.approx(12.6 - 0.5 * 4 * 200 / 500)  # 12.2 V
    assert firmware_battery_v(12.6, (1500,) * 6 + (1900,) * 2) == 12.6  # only SERVO1..6 count
    for batt_v in (12.6, 15.0):
        phys = JsonPhysics(battery_v=batt_v)
        for k in range(3):
            phys.handle(_pkt16(k, pwm))
        bank = phys.sim.thruster_bank
        v = firmware_battery_v(batt_v, pwm)
        assert bank.supply_v == pytest.approx(v)
        table = load_t200_table(max(12.0, v))
        assert_allclose(bank.commanded_thrust_n, table.thrust(np.array(pwm, dtype=float)), rtol=1e-12)
    with pytest.raises(ValueError, match="battery_v"):
        JsonPhysics(battery_v=0.0)


# --- sequencing and motors (pure) ---------------------------------------------------------

def test_zero_pulses_are_no_signal_not_full_reverse():
    """SITL sends 0 on outputs it does not drive; the motors stay stopped."""
    a, b = JsonPhysics(initial_depth_m=3.0), JsonPhysics(initial_depth_m=3.0)
    for k in range(100):
        ra = a.handle(_pkt16(k, (0,) * 6))
        rb = b.handle(_pkt16(k, (1500,) * 6))
    sa, sb = json.loads(ra), json.loads(rb)
    # the battery field is the firmware's model of its own outputs, 0 us included (3.6 V)
    assert sa.pop("battery")["voltage"] == pytest.approx(12.6 - 9.0) and sb.pop("battery")["voltage"] == 12.6
    assert sa == sb
    assert np.all(a.sim.pwm_us == 1500.0)


def test_only_servo_1_to_6_drive_the_motors():
    a, b = JsonPhysics(initial_depth_m=3.0), JsonPhysics(initial_depth_m=3.0)
    for k in range(50):
        ra = a.handle(_pkt16(k, (1600,) * 6, rest=(1900,) * 10))
        rb = b.handle(_pkt16(k, (1600,) * 6, rest=(1100,) * 10))
    assert ra == rb
    assert_allclose(a.sim.pwm_us, [1600.0] * 6)


def test_floating_at_equilibrium_reads_minus_g():
    vp = VehicleParams()
    z_eq = -vp.height_m * (1.0 - vp.weight_n / vp.buoyancy_n)  # where buoyancy equals weight
    phys = JsonPhysics(initial_depth_m=z_eq)
    for k in range(400):
        state = json.loads(phys.handle(_pkt16(k)))
        assert_allclose(state["imu"]["accel_body"], [0.0, 0.0, -G], rtol=0, atol=1e-9)
    assert_allclose(state["position"], [0.0, 0.0, z_eq], rtol=0, atol=1e-9)


def test_missed_frames_are_counted_and_take_one_step():
    phys = JsonPhysics()
    t = [json.loads(phys.handle(_pkt16(k)))["timestamp"] for k in (0, 1, 5)]
    assert_allclose(t, [1 / 400, 2 / 400, 3 / 400], rtol=0, atol=1e-15)
    assert phys.stats.missed == 3 and phys.stats.frames == 3


def test_a_frame_count_far_behind_is_a_restart_a_near_one_is_late():
    phys = JsonPhysics()
    for k in range(200):
        phys.handle(_pkt16(k))
    assert phys.handle(_pkt16(150)) is None  # within the reorder window: late, ignored
    assert phys.stats.stale == 1 and phys.stats.restarts == 0
    state = json.loads(phys.handle(_pkt16(100)))  # 99 behind: the firmware started over
    assert phys.stats.restarts == 1
    assert_allclose(state["timestamp"], 1 / 400, rtol=0, atol=1e-15)


def test_frame_zero_always_restarts_even_just_after_start():
    phys = JsonPhysics()
    for k in range(5):
        phys.handle(_pkt16(k))
    state = json.loads(phys.handle(_pkt16(0)))
    assert phys.stats.restarts == 1
    assert_allclose(state["timestamp"], 1 / 400, rtol=0, atol=1e-15)


def test_frame_rate_change_keeps_lock_step_timestamps():
    phys = JsonPhysics(initial_depth_m=2.0)
    ts = [json.loads(phys.handle(_pkt16(k, rate=400)))["timestamp"] for k in range(4)]
    ts += [json.loads(phys.handle(_pkt16(k, rate=200)))["timestamp"] for k in range(4, 8)]
    assert_allclose(np.diff(ts), [1 / 400] * 3 + [1 / 200] * 4, rtol=0, atol=1e-15)
    assert phys.frame_rate_hz == 200
    assert_allclose(phys.sim.time_s, ts[-1], rtol=0, atol=1e-12)  # 200 Hz frames: 2 substeps each


def test_a_slow_frame_rate_still_steps_exactly_one_frame():
    phys = JsonPhysics(initial_depth_m=2.0)
    direct = BlueROV2Sim(initial_depth_m=2.0, physics_rate_hz=200.0)
    direct.thruster_bank.set_supply_v(firmware_battery_v(12.6, (1500, 1500, 1500, 1500, 1700, 1700)))
    for k in range(50):  # 50 Hz frames: 4 substeps of the 200 Hz physics each
        state = json.loads(phys.handle(_pkt16(k, (1500, 1500, 1500, 1500, 1700, 1700), rate=50)))
        direct.set_pwm([1500, 1500, 1500, 1500, 1700, 1700])
        direct.step(1 / 50)
    assert_allclose(state["timestamp"], 1.0, rtol=0, atol=1e-12)
    assert_allclose(state["position"], direct.eta[:3], rtol=0, atol=1e-12)
