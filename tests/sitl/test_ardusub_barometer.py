"""The barometer's ground pressure as ArduSub keeps it (sitl/ardusub/barometer.py), in bytes.

A boot at depth reads that depth as 0 (AP_Baro::calibrate(false) at boot keeps the first
reading when nothing was saved); above it the firmware re-zeros (Sub::read_barometer ->
AP_Baro::update_calibration), announcing BARO<n>_GND_PRESS at most every 10 s;
MAV_CMD_PREFLIGHT_CALIBRATION param3 = 1 refuses while armed ("Disarm to allow calibration",
GCS_Common.cpp) and otherwise blocks ~1.6 s, saves and announces the new ground pressure and
then answers ACCEPTED (GCS_MAVLink_Sub.cpp, AP_Baro.cpp).
"""

from __future__ import annotations

import pytest

from gcs.link.codec import mavlink
from sitl.ardusub.barometer import CALIBRATION_S, NOTIFY_PERIOD_S
from sitl.ardusub.navigation import ARDUSUB_RHO_G

CAL = mavlink.MAV_CMD_PREFLIGHT_CALIBRATION


def _gnd(msgs, name="BARO2_GND_PRESS"):
    return [m.param_value for m in msgs if m.get_type() == "PARAM_VALUE" and m.param_id == name]


def _app_depth(gcs, ground_pa):
    """Depth (m) as a station converts SCALED_PRESSURE2 with a ground pressure it holds."""
    sp = [m for m in gcs.poll() + gcs.run(0.2) if m.get_type() == "SCALED_PRESSURE2"][-1]
    return (sp.press_abs * 100.0 - ground_pa) / ARDUSUB_RHO_G


def _read_gnd(gcs):
    gcs.send(mavlink.MAVLink_param_request_read_message(1, 1, b"BARO2_GND_PRESS", -1))
    return _gnd(gcs.poll())[-1]


def test_a_boot_at_depth_reads_that_depth_as_zero(make_vehicle, new_gcs):
    v = make_vehicle(initial_depth_m=0.3, boot_depth_m=0.3)
    g = new_gcs(v)
    assert _read_gnd(g) == pytest.approx(v.sim.environment.pressure_pa(0.3))
    assert v.depth_estimate_m() == pytest.approx(0.0, abs=0.005)
    surfaced = make_vehicle(initial_depth_m=0.3)  # powered on at the surface, then put at 0.3 m
    assert surfaced.depth_estimate_m() == pytest.approx(0.3, abs=0.01)


def test_above_its_boot_point_the_firmware_re_zeros_and_announces_at_most_every_10_s(make_vehicle, new_gcs):
    v = make_vehicle(initial_depth_m=0.3, boot_depth_m=0.3)  # disarmed: it floats up
    g = new_gcs(v)
    held = _read_gnd(g)  # what a station read at connect
    msgs = g.run(25.0)
    assert v.sim.depth_m < 0.05, "the vehicle should have floated up"
    # the firmware's own depth followed it up: never the -0.3 m a stale ground pressure gives
    assert v.depth_estimate_m() == pytest.approx(v.sim.depth_m if v.sim.depth_m > 0 else 0.0, abs=0.02)
    assert v.ground_pa < held - 0.25 * ARDUSUB_RHO_G
    announced = _gnd(msgs)
    times = [m for m in msgs if m.get_type() == "PARAM_VALUE" and m.param_id == "BARO2_GND_PRESS"]
    assert 1 <= len(announced) <= 25.0 / NOTIFY_PERIOD_S + 1, announced
    assert len(times) == len(announced)
    # the rise went on after the first announcement: a station that only listens is behind
    assert announced[0] > v.ground_pa + 0.05 * ARDUSUB_RHO_G
    assert _read_gnd(g) == pytest.approx(v.ground_pa)  # asking again gives the current one


def test_a_fresh_boot_says_nothing_in_its_first_10_s(make_vehicle, new_gcs):
    v = make_vehicle(initial_depth_m=0.3, boot_depth_m=0.3, boot_elapsed_s=0.0)
    g = new_gcs(v)
    msgs = g.run(9.5)
    assert v.ground_pa < v.sim.environment.pressure_pa(0.3) - 0.1 * ARDUSUB_RHO_G  # re-zeroed on the way up
    assert _gnd(msgs) == []  # AP_Baro::_last_notify_ms starts at 0: no notify before 10 s of uptime


def test_a_boot_at_the_surface_never_re_zeros_at_depth(make_vehicle, new_gcs):
    v = make_vehicle(initial_depth_m=0.2)
    g = new_gcs(v)
    surface = v.sim.environment.pressure_pa(0.0)
    g.run(1.0)
    assert v.sim.depth_m > 0.1 and v.ground_pa == surface  # below it: untouched (dry runs keep their figures)
    g.run(20.0)  # floated up: re-zeroed by at most the Bar30's quantisation (10 Pa steps, 1 mm)
    assert v.sim.depth_m < 0.05 and surface - 10.0 <= v.ground_pa <= surface


def test_preflight_calibration_blocks_then_saves_announces_and_acknowledges(make_vehicle, new_gcs):
    v = make_vehicle(initial_depth_m=0.3, boot_depth_m=0.3)
    g = new_gcs(v)
    g.run(20.0)  # floated up and re-zeroed (to the lowest reading seen)
    before = v.ground_pa
    assert g.command(CAL, 0, 0, 1) is None  # no ACK yet: calibrate() blocks the main loop
    during = g.run(CALIBRATION_S - 0.05, dt=0.01)
    assert {m.get_type() for m in during} <= {"HEARTBEAT", "STATUSTEXT"}
    assert g.texts(g.inbox)[-1] == "Calibrating barometer"
    after = g.run(0.2, dt=0.01)
    ack = g.of_type(after, "COMMAND_ACK")
    assert [(a.command, a.result, a.target_system, a.target_component) for a in ack] == [
        (CAL, mavlink.MAV_RESULT_ACCEPTED, 255, 190)]
    assert {"Barometer 1 calibration complete", "Barometer 2 calibration complete"} <= set(g.texts(after))
    saved = v.baro_saved_pa
    assert saved is not None and _gnd(after) == [pytest.approx(saved)]
    assert _gnd(after, "BARO1_GND_PRESS") == [pytest.approx(saved)]
    assert saved != before  # the mean of 5 reads, not the lowest one
    assert g.of_type(g.run(0.5), "ATTITUDE")  # the streams are back


def test_preflight_calibration_refusals_are_the_firmwares(make_vehicle, new_gcs):
    v = make_vehicle()
    g = new_gcs(v)
    g.manual()
    assert g.arm().result == mavlink.MAV_RESULT_ACCEPTED
    ack = g.command(CAL, 0, 0, 1)
    assert ack.result == mavlink.MAV_RESULT_FAILED
    assert g.texts(g.inbox)[-1] == "Disarm to allow calibration"
    g.disarm()
    assert g.command(CAL, 0, 0, 0).result == mavlink.MAV_RESULT_UNSUPPORTED  # nothing asked
    assert g.command(CAL, 0, 0, 1, 0, 0, 1).result == mavlink.MAV_RESULT_UNSUPPORTED  # compassmot
    assert v.baro_saved_pa is None


def test_a_saved_calibration_survives_a_reboot_at_depth(make_vehicle, new_gcs):
    v = make_vehicle()
    g = new_gcs(v)
    g.command(CAL, 0, 0, 1)
    g.run(CALIBRATION_S + 0.1, dt=0.01)
    saved = v.baro_saved_pa
    assert saved == pytest.approx(v.sim.environment.pressure_pa(0.0), abs=20.0)
    rebooted = make_vehicle(initial_depth_m=0.5, boot_depth_m=0.5, saved_ground_pa=saved)
    assert rebooted.ground_pa == saved
    assert rebooted.depth_estimate_m() == pytest.approx(0.5, abs=0.01)  # the true depth, not 0
