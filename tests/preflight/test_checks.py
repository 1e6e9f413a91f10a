"""Each pre-dive check's ok, warn and fail case, injected into the in-process simulator.

Every injected condition must turn its own line (and the lines it implies) to warn or fail
with an action, and the rest of the checklist must stay ok; where the action is a profile
change, applying it must turn the line back to ok.
"""

from __future__ import annotations

import math

import pytest

from gcs.link.codec import mavlink
from gcs.preflight import refusal, run_checks
from gcs.preflight.signals import needs
from gcs.profile import load_profile

from .conftest import BOOTED, PROFILES, Station, check, drop_tx, set_param, tuned

ALL_OK_NAMES = ["vehicle", "gcs sysid", "signing", "ekf", "boot", "signal ATTITUDE", "signal SCALED_PRESSURE2",
                "signal SERVO_OUTPUT_RAW", "signal SYS_STATUS", "signal SCALED_IMU2", "depth sensor", "positioning",
                "stations", "one pilot", "rates restored", "failsafe pilot", "failsafe gcs", "pilot gain",
                "override timeout", "battery", "start depth", "start heading", "envelope", "legs"]


def only_changed(res, expected: dict[str, str]) -> None:
    """The lines in ``expected`` have those levels (and an action); every other line is ok."""
    levels = res.levels()
    for name, level in expected.items():
        assert levels[name] == level, res.line(name).line()
        if level != "ok":
            assert res.line(name).action, res.line(name).line()
    others = {n: lv for n, lv in levels.items() if n not in expected and lv != "ok"}
    assert not others, [res.line(n).line() for n in others]


def test_a_booted_stock_vehicle_passes_every_check(booted):
    res = check(booted)
    assert [c.name for c in res.checks] == ALL_OK_NAMES
    only_changed(res, {})
    assert refusal(res.checks) is None
    assert "ArduSub 4.7.0-dev" in res.line("vehicle").seen
    # rates measured, not assumed: what was asked arrived at about that rate
    att = res.obs.probes["ATTITUDE"]
    assert att.asked_hz == 50.0 and att.rate_hz == pytest.approx(50.0, rel=0.05)
    assert res.obs.probes["SCALED_IMU2"].rate_hz == pytest.approx(100.0, rel=0.05)


# -- identity -------------------------------------------------------------------------------------

def test_no_autopilot_version_answer_warns_and_nothing_else(booted):
    res = check(booted, prepare=drop_tx(lambda m: m.get_type() == "COMMAND_LONG"
                                        and m.command == mavlink.MAV_CMD_REQUEST_MESSAGE))
    only_changed(res, {"vehicle": "warn"})
    assert "AUTOPILOT_VERSION" in res.line("vehicle").seen


def test_no_vehicle_on_the_link_is_one_failing_line(booted):
    quiet = tuned(connection__heartbeat_timeout_s=1.0)
    res = check(quiet, prepare=drop_rx_everything)
    assert [c.level for c in res.checks] == ["fail"]
    assert "no vehicle heartbeat within 1 s" in res.checks[0].seen and res.checks[0].action


def drop_rx_everything(sim, session):
    session.link.transport.deliver = lambda: None  # nothing the vehicle sends reaches us


def test_wrong_gcs_sysid_fails_with_the_profile_fix(booted):
    res = check(booted, prepare=set_param("MAV_GCS_SYSID", 200))
    only_changed(res, {"gcs sysid": "fail"})
    c = res.line("gcs sysid")
    assert "MAV_GCS_SYSID is 200 but we are sysid 255" in c.seen
    assert "connection.gcs_sysid: 200" in c.action
    assert refusal(res.checks).startswith("preflight: gcs sysid: MAV_GCS_SYSID is 200")
    # the fix: our sysid as the vehicle's (the simulator built for it has MAV_GCS_SYSID 200)
    fixed = check(tuned(connection__gcs_sysid=200))
    assert fixed.line("gcs sysid").level == "ok"


def test_unanswered_gcs_sysid_parameter_warns(booted):
    res = check(booted, prepare=drop_tx(lambda m: m.get_type() == "PARAM_REQUEST_READ"
                                        and m.param_id in ("MAV_GCS_SYSID", "SYSID_MYGCS")))
    only_changed(res, {"gcs sysid": "warn"})


# -- signing --------------------------------------------------------------------------------------

KEY = bytes(range(32))


def vehicle_signs(key: bytes):
    """Install ``key`` on the vehicle (SETUP_SIGNING frame, as an owner's GCS would send it)."""
    from pymavlink.dialects.v20 import ardupilotmega as mav2

    from gcs.link.signing import signing_timestamp

    def prepare(sim, session):
        owner = mav2.MAVLink(None, srcSystem=255, srcComponent=190)
        now = signing_timestamp(session.clock.wall_epoch_s() + session.clock.now())
        sim.receive(bytes(mav2.MAVLink_setup_signing_message(1, 1, list(key), now).pack(owner)),
                    session.link.transport.link_id)
        assert sim.signing_enabled
    return prepare


def test_signing_on_both_sides_is_ok(booted):
    from gcs.runtime.runner import LinkOptions

    res = check(booted, prepare=vehicle_signs(KEY), opts=LinkOptions(signing_key=KEY))
    only_changed(res, {})
    assert res.line("signing").seen.startswith("on: the vehicle signs with our key")


def test_a_signing_vehicle_we_cannot_sign_for_fails(booted):
    res = check(booted, prepare=vehicle_signs(KEY))
    assert res.line("signing").level == "fail" and "--key-file" in res.line("signing").action
    # it drops our unsigned requests: what needed an answer is unknown, never ok by default
    assert res.line("gcs sysid").level == "warn"


def test_signing_with_a_vehicle_that_does_not_warns(booted):
    from gcs.runtime.runner import LinkOptions

    res = check(booted, opts=LinkOptions(signing_key=KEY))
    only_changed(res, {"signing": "warn"})
    assert "--setup-signing" in res.line("signing").action


# -- readiness ------------------------------------------------------------------------------------

def test_a_booting_vehicle_warns_on_its_ekf_and_boot():
    fresh = tuned(sim__boot_elapsed_s=0.0)
    res = check(fresh)
    only_changed(res, {"ekf": "warn", "boot": "warn"})
    assert "EKF flags" in res.line("ekf").seen
    assert "DCM" in res.line("boot").seen
    # a moment later the same vehicle is done: both ok (the boot texts were heard, in order)
    later = check(fresh, sim_profile=tuned(sim__boot_elapsed_s=0.0), prepare=lambda sim, s: sim.advance(7.0))
    assert later.line("ekf").level == "ok"


# -- signals and positioning ------------------------------------------------------------------------

def test_a_depth_source_a_stock_vehicle_lacks_fails_and_names_the_alternatives():
    p = tuned(mission__depth_source="local_position_ned", estimator__depth="differentiator")
    res = check(p)
    only_changed(res, {"signal LOCAL_POSITION_NED": "fail"})
    c = res.line("signal LOCAL_POSITION_NED")
    assert "no LOCAL_POSITION_NED (stock vehicle, no DVL" in c.seen
    assert "set mission.depth_source:" in c.action
    for alt in ("global_position_int", "scaled_pressure2", "scaled_pressure"):
        assert alt in c.action
    # with positioning (a DVL) the same profile passes
    dvl = check(p, sim_profile=tuned(mission__depth_source="local_position_ned", estimator__depth="differentiator",
                                     sim__positioning=True))
    assert dvl.line("signal LOCAL_POSITION_NED").level == "ok"
    assert dvl.line("positioning").seen.startswith("LOCAL_POSITION_NED at 50 Hz")


def test_xy_profile_on_a_stock_vehicle_fails_positioning_and_passes_with_a_dvl():
    circle = load_profile(PROFILES / "circle-smcft.yaml", overrides=BOOTED)
    assert "x" in circle.controller.axes
    stock = check(circle, sim_profile=load_profile(PROFILES / "circle-smcft.yaml",
                                                   overrides={**BOOTED, "sim.positioning": False}))
    assert stock.line("positioning").level == "fail"
    assert "controller.axes" in stock.line("positioning").action
    dvl = check(circle, sim_profile=load_profile(PROFILES / "circle-smcft.yaml",
                                                 overrides={**BOOTED, "sim.positioning": True}))
    assert dvl.line("positioning").level == "ok"


def test_an_imu_slower_than_asked_warns(booted):
    res = check(booted, prepare=drop_tx(lambda m: m.get_type() == "COMMAND_LONG"
                                        and m.command == mavlink.MAV_CMD_SET_MESSAGE_INTERVAL
                                        and int(m.param1) == mavlink.MAVLINK_MSG_ID_SCALED_IMU2))
    # not asked for, SCALED_IMU2 streams at the default 2 Hz: far below the 100 Hz asked
    c = res.line("signal SCALED_IMU2")
    assert c.level == "warn" and "slower than asked" in c.seen
    only_changed(res, {"signal SCALED_IMU2": "warn"})


def test_the_needs_are_what_a_mission_asks_for(booted):
    """needs() mirrors Session.assert_streams + the mission's extras: ask with the mission's
    own code on a fresh simulator, then read what the vehicle was told, message by message."""
    import asyncio

    from gcs.runtime.build import build_plan
    from gcs.runtime.mission import Mission
    from gcs.runtime.runner import sim_session

    for p in (booted, tuned(loop__trigger="fixed", loop__rate_hz=10.0),
              load_profile(PROFILES / "circle-smcft.yaml", overrides={**BOOTED, "sim.positioning": True})):
        async def asked(p=p):
            session, sim = sim_session(p)
            await session.open()
            await Mission(build_plan(p), session).assert_streams()
            return sim, session
        sim, session = asyncio.run(asked())
        streams = sim._links[session.link.transport.link_id].streams  # the simulator's own record
        for n in needs(p):
            mid = getattr(mavlink, f"MAVLINK_MSG_ID_{n.name}")
            assert streams.interval_s(mid) == pytest.approx(1.0 / n.asked_hz), n


# -- other stations -------------------------------------------------------------------------------

def test_a_station_setting_rates_during_the_check_is_named(booted):
    st = Station(sysid=250, compid=190, rate_hz=4)
    res = check(booted, during=(st,))
    assert st.sent > 0
    c = res.line("stations")
    assert c.level == "warn" and "changed under us" in c.seen and "GCS sysid 250 compid 190" in c.seen
    assert "--streamrate -1" in c.action
    for name in ("signal ATTITUDE", "signal SCALED_PRESSURE2", "signal SCALED_IMU2"):
        assert res.line(name).level == "warn" and "another station" in res.line(name).seen
    att = res.obs.probes["ATTITUDE"]
    assert att.end_us == 250000  # the vehicle says 4 Hz at the end: REQUEST_DATA_STREAM won
    only_changed(res, {"stations": "warn", "signal ATTITUDE": "warn", "signal SCALED_PRESSURE2": "warn",
                       "signal SCALED_IMU2": "warn", "signal SERVO_OUTPUT_RAW": "warn"})


def test_a_quiet_station_is_listed_and_ok(booted):
    res = check(booted, during=(Station(sysid=250, request_streams=False),))
    only_changed(res, {})
    assert "GCS sysid 250 compid 190" in res.line("stations").seen


def test_a_station_with_our_sysid_warns(booted):
    res = check(booted, during=(Station(sysid=255, compid=191, request_streams=False),))
    only_changed(res, {"stations": "warn"})
    assert "our sysid 255" in res.line("stations").seen


def test_probed_rates_are_put_back_as_they_were(booted):
    """Ask the simulator itself (GET_MESSAGE_INTERVAL frames on the same link) after the check."""
    res = check(booted)
    assert res.line("rates restored").level == "ok"
    for p in res.obs.probes.values():
        assert p.before_us is not None and p.restored_us == p.before_us, p
        assert p.probe_us == p.asked_us or p.name == "SYS_STATUS", p  # ours took while probing


# -- failsafe settings ----------------------------------------------------------------------------

@pytest.mark.parametrize(("name", "value", "line", "level", "word"), [
    ("FS_PILOT_INPUT", 0, "failsafe pilot", "warn", "FS_PILOT_INPUT 2"),
    ("FS_PILOT_TIMEOUT", 0.4, "failsafe pilot", "warn", "FS_PILOT_TIMEOUT to 2-3 s"),
    ("FS_PILOT_TIMEOUT", 30.0, "failsafe pilot", "warn", "FS_PILOT_TIMEOUT to 2-3 s"),
    ("FS_GCS_ENABLE", 0, "failsafe gcs", "warn", "FS_GCS_ENABLE 2"),
    ("FS_GCS_TIMEOUT", 1.0, "failsafe gcs", "warn", "FS_GCS_TIMEOUT"),
    ("RC_OVERRIDE_TIME", 0, "override timeout", "fail", "RC_OVERRIDE_TIME 3"),
    ("RC_OVERRIDE_TIME", -1, "override timeout", "warn", "RC_OVERRIDE_TIME 3"),
])
def test_failsafe_settings(booted, name, value, line, level, word):
    res = check(booted, prepare=set_param(name, value))
    only_changed(res, {line: level})
    assert word in res.line(line).action


def test_no_failsafe_at_all_fails_the_override_line(booted):
    def both(sim, session):
        set_param("RC_OVERRIDE_TIME", -1)(sim, session)
        set_param("FS_PILOT_INPUT", 0)(sim, session)
    res = check(booted, prepare=both)
    only_changed(res, {"override timeout": "fail", "failsafe pilot": "warn"})


def test_pilot_gain_is_not_a_question_with_rc_override():
    res = check(tuned(output__mode="rc_override"))
    assert res.line("pilot gain").seen.startswith("not used")
    gainless = check(tuned(), prepare=drop_pilot_gain)
    only_changed(gainless, {"pilot gain": "warn"})
    assert "JS_GAIN_DEFAULT 0.5" in gainless.line("pilot gain").seen


def drop_pilot_gain(sim, session):
    """The vehicle's PilotGain NAMED_VALUE_FLOAT never reaches us (older firmware)."""
    from pymavlink.dialects.v20 import ardupilotmega as mav2

    feed = session.link.feed
    dec = mav2.MAVLink(None)

    def no_gain(data: bytes, t_rx=None):
        keep = b"".join(bytes(m.get_msgbuf()) for m in (dec.parse_buffer(data) or [])
                        if not (m.get_type() == "NAMED_VALUE_FLOAT" and m.name == "PilotGain"))
        feed(keep, t_rx)
    session.link.feed = no_gain  # the transport delivers to it from open() on


# -- the profile against the vehicle ----------------------------------------------------------------

def test_battery_mismatch_warns_when_fixed_and_the_suggested_settings_fix_it():
    vehicle_13v = tuned(sim__battery_v=13.0)
    res = check(tuned(output__thrust_voltage="fixed"), sim_profile=vehicle_13v)
    only_changed(res, {"battery": "warn"})
    c = res.line("battery")
    assert c.seen.startswith("13.0 V") and "assumes 14.8 V" in c.seen
    assert "output.thrust_voltage: reported" in c.action and "output.battery_v: 13" in c.action
    fixed = check(tuned(output__thrust_voltage="fixed", output__battery_v=13.0), sim_profile=vehicle_13v)
    assert fixed.line("battery").level == "ok"
    follows = check(tuned(), sim_profile=vehicle_13v).line("battery")  # the default: the model follows it
    assert follows.level == "ok" and "the thrust model follows the reported voltage" in follows.seen
    assert "output.battery_v" not in follows.seen + follows.action


def test_an_empty_pack_warns_that_the_model_clamps_at_12_v():
    c = check(tuned(), sim_profile=tuned(sim__battery_v=12.0)).line("battery")
    assert c.level == "warn" and "clamped to 12 V" in c.seen and c.action == "charge or swap the battery"


def test_an_unreachable_tb_fails_with_the_tb_that_works():
    weak = {"z": 80, "roll": 8, "yaw": 1.0}  # N·m: the heading clamp of a weak vehicle
    far = tuned(sim__initial_yaw_deg=90.0, controller__tau_limit=weak)  # 180 deg from the start at 270
    res = check(far)
    only_changed(res, {"start heading": "fail"})
    c = res.line("start heading")
    assert "heading 90°" in c.seen and "needs t_b >=" in c.seen
    assert c.action.startswith("choose a larger t_b or turn towards the reference first")
    tb_min = float(c.seen.split("needs t_b >= ")[1].split(" s")[0])
    assert 5.0 < tb_min < 60.0
    ok = check(tuned(sim__initial_yaw_deg=90.0, controller__tau_limit=weak, controller__t_b_s=tb_min))
    assert ok.line("start heading").level == "ok"
    near = check(tuned(sim__initial_yaw_deg=265.0, controller__tau_limit=weak))  # or turn first
    assert near.line("start heading").level == "ok"


def test_an_unreachable_depth_tb_fails():
    res = check(tuned(controller__tau_limit={"z": 6.0, "roll": 8, "yaw": 20}))
    only_changed(res, {"start depth": "fail"})
    assert "move towards the target depth first" in res.line("start depth").action
    hopeless = check(tuned(controller__tau_limit={"z": 3.0, "roll": 8, "yaw": 20}))
    assert "no t_b is feasible" in hopeless.line("start depth").seen
    assert "raise controller.tau_limit.z" in hopeless.line("start depth").action


def test_a_vehicle_outside_the_depth_envelope_fails():
    narrow = tuned(safety__min_depth_m=0.2)  # the booted vehicle floats at ~0.1 m
    res = check(narrow, sim_profile=tuned())
    only_changed(res, {"envelope": "fail"})
    assert "outside [0.2, 0.95] m" in res.line("envelope").seen


def test_checks_are_pure_in_the_profile(booted):
    """The same observation checked against another profile needs no new connection."""
    res = check(booted)
    other = run_checks(res.obs, tuned(output__battery_v=12.0, output__thrust_voltage="fixed"))
    assert {c.name: c.level for c in other}["battery"] == "warn"
    assert math.isclose(res.obs.tm.battery.value.voltage_v, 14.8, abs_tol=0.1)


def test_a_second_pilot_the_vehicle_obeys_fails_naming_it_and_one_it_ignores_warns(booted):
    qgc = check(booted, during=(Station(sysid=255, compid=191, request_streams=False, pilot=True),))
    only_changed(qgc, {"one pilot": "fail", "stations": "warn"})  # (a GCS with our sysid: its own line)
    c = qgc.line("one pilot")
    assert c.seen.startswith("GCS sysid 255 compid 191 sends MANUAL_CONTROL: the vehicle obeys sysid 255")
    assert "Enable joystick input" in c.action
    assert refusal(qgc.checks).startswith("preflight: one pilot: GCS sysid 255 compid 191")
    other = check(booted, during=(Station(sysid=250, request_streams=False, pilot=True),))
    only_changed(other, {"one pilot": "warn"})
    assert "ignored by the vehicle (it obeys sysid 255 only)" in other.line("one pilot").seen


def test_a_leg_its_t_b_cannot_reach_fails_naming_it_and_a_longer_one_passes():
    weak = {"z": 80, "roll": 8, "yaw": 1.0}  # N·m: a weak heading clamp
    legs = [{"at_s": 5.0, "depth": 0.4}, {"at_s": 20.0, "heading_deg": 60.0, "t_b_s": 1.0}]
    res = check(tuned(controller__tau_limit=weak, mission__legs=legs))  # starts at 240: 180 deg to turn
    only_changed(res, {"legs": "fail"})
    c = res.line("legs")
    assert c.seen.startswith("leg 1 (at 20 s): heading error 180° needs t_b >=") and "mission.legs[1]" in c.action
    legs[1]["t_b_s"] = 30.0
    assert check(tuned(controller__tau_limit=weak, mission__legs=legs)).line("legs").level == "ok"


def test_a_hold_started_at_the_surface_warns_and_a_first_depth_leg_clears_it():
    from .conftest import PROFILES

    def hold(**over):
        return load_profile(PROFILES / "hold-smcft-50hz.yaml", overrides={**BOOTED, "sim.initial_depth_m": 0.0,
                                                                          **over})
    c = check(hold()).line("start depth")
    assert c.level == "warn" and "a hold here holds the surface" in c.seen and "t: depth=0.5" in c.action
    leg = check(hold(**{"mission.legs": [{"at_s": 1.0, "depth": 0.5}]})).line("start depth")
    assert leg.level == "ok", leg.line()
    deep = check(hold(**{"sim.initial_depth_m": 0.4})).line("start depth")
    assert deep.level == "ok", deep.line()
