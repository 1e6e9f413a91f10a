"""The pure parts of the pre-dive check on hand-made observations: what the simulator
cannot easily be made to do (an EKF rejecting a sensor, old firmware)."""

from gcs.link.codec import mavlink
from gcs.preflight.checks import Check, Observation, ekf, identity, same_interval, version_text
from gcs.samples import EkfStatus, Sample


def test_interval_agreement():
    assert same_interval(20000, 21000) and not same_interval(20000, 250000)
    assert same_interval(-1, 0)  # both "not streamed"
    assert not same_interval(None, 20000) and not same_interval(-1, 20000)


def test_version_text_decodes_flight_sw_version():
    assert version_text((4 << 24) | (7 << 16) | (0 << 8) | mavlink.FIRMWARE_VERSION_TYPE_DEV) == "4.7.0-dev"
    assert version_text((4 << 24) | (5 << 16) | (2 << 8) | mavlink.FIRMWARE_VERSION_TYPE_OFFICIAL) == "4.5.2"


def _heard(**kw) -> Observation:
    return Observation(link="test", our_sysid=255, heard_vehicle=True, vehicle_sysid=1, vehicle_compid=1,
                       vehicle_type=mavlink.MAV_TYPE_SUBMARINE, autopilot=mavlink.MAV_AUTOPILOT_ARDUPILOTMEGA, **kw)


def test_old_firmware_warns_and_another_autopilot_fails():
    old = identity(_heard(flight_sw_version=(4 << 24) | (0 << 16) | mavlink.FIRMWARE_VERSION_TYPE_OFFICIAL))
    assert old.level == "warn" and "older than 4.1" in old.action
    px4 = _heard()
    px4.autopilot = mavlink.MAV_AUTOPILOT_PX4
    assert identity(px4).level == "fail"


def test_an_ekf_rejecting_a_sensor_warns():
    obs = _heard()
    obs.tm.ekf = Sample(EkfStatus(0xA7, 0.1, 0.2, 1.3), 30.0, 30.0)
    c = ekf(obs)
    assert c.level == "warn" and "compass 1.30" in c.seen and "innovation test ratio" in c.seen
    obs.tm.ekf = Sample(EkfStatus(0xA7, 0.1, 0.2, 0.3), 30.0, 30.0)
    assert ekf(obs).level == "ok"


def test_a_line_is_level_name_seen_and_action():
    assert Check("battery", "warn", "12.0 V", "set output.battery_v: 12").line() == \
        "WARN battery: 12.0 V -> set output.battery_v: 12"
    assert Check("vehicle", "ok", "ArduSub 4.7.0-dev").line() == "OK   vehicle: ArduSub 4.7.0-dev"
