"""Conformance: PARAM_REQUEST_LIST / PARAM_REQUEST_READ / PARAM_SET of the simulated ArduSub."""

from __future__ import annotations

import math

import pytest

from gcs.link.codec import mavlink
from sitl.ardusub import ArduSubVehicle

REQUIRED = {
    "MAV_GCS_SYSID": 255, "SYSID_MYGCS": 255, "SYSID_THISMAV": 1, "JS_GAIN_DEFAULT": 0.5,
    "JS_GAIN_MIN": 0.25, "JS_GAIN_MAX": 1.0, "JS_GAIN_STEPS": 4, "JS_THR_GAIN": 1.0,
    "FS_PILOT_INPUT": 2, "FS_PILOT_TIMEOUT": 3.0, "FS_GCS_ENABLE": 2, "FS_GCS_TIMEOUT": 5.0,
    "RC_OVERRIDE_TIME": 3.0, "PILOT_SPEED_UP": 50, "BARO_SPEC_GRAV": 1.0,
    "MAV1_EXTRA1": 10, "SR0_EXTRA1": 10, "MAV1_EXTRA2": 10, "SR0_POSITION": 3,
    "MAV1_RAW_SENS": 2, "SR0_EXT_STAT": 2, "MAV1_RC_CHAN": 2,
}


def _read(g, name=None, index=-1):
    pid = (name or "").encode()
    g.send(mavlink.MAVLink_param_request_read_message(1, 1, pid, index))
    return g.of_type(g.poll(), "PARAM_VALUE")


def _set(g, name, value, ptype=mavlink.MAV_PARAM_TYPE_REAL32):
    g.send(mavlink.MAVLink_param_set_message(1, 1, name.encode(), value, ptype))
    return g.of_type(g.poll(), "PARAM_VALUE")


def test_param_request_list(gcs):
    gcs.send(mavlink.MAVLink_param_request_list_message(1, 1))
    pv = gcs.of_type(gcs.poll(), "PARAM_VALUE")
    assert len(pv) == pv[0].param_count
    assert sorted(p.param_index for p in pv) == list(range(len(pv)))
    values = {p.param_id: p.param_value for p in pv}
    assert len(values) == len(pv)  # names unique
    for name, default in REQUIRED.items():
        assert values[name] == pytest.approx(default, abs=1e-6), name


def test_param_types(gcs):
    assert _read(gcs, "MAV_GCS_SYSID")[0].param_type == mavlink.MAV_PARAM_TYPE_INT16
    assert _read(gcs, "FS_PILOT_INPUT")[0].param_type == mavlink.MAV_PARAM_TYPE_INT8
    assert _read(gcs, "JS_GAIN_DEFAULT")[0].param_type == mavlink.MAV_PARAM_TYPE_REAL32


def test_read_by_name_and_by_index(gcs):
    by_name = _read(gcs, "FS_GCS_TIMEOUT")
    assert len(by_name) == 1
    p = by_name[0]
    assert (p.param_id, p.param_value) == ("FS_GCS_TIMEOUT", 5.0)
    by_index = _read(gcs, index=p.param_index)
    assert by_index[0].param_id == "FS_GCS_TIMEOUT"


def test_unknown_name_gets_no_reply(gcs):
    assert _read(gcs, "JS_GAIN") == []  # there is no JS_GAIN in ArduSub
    assert _set(gcs, "NO_SUCH_PARAM", 3.0) == []
    assert _read(gcs, index=30000) == []


def test_set_is_echoed(gcs):
    pv = _set(gcs, "FS_PILOT_TIMEOUT", 1.5)
    assert len(pv) == 1 and pv[0].param_id == "FS_PILOT_TIMEOUT" and pv[0].param_value == 1.5
    assert gcs.vehicle.param("FS_PILOT_TIMEOUT") == 1.5
    assert _read(gcs, "FS_PILOT_TIMEOUT")[0].param_value == 1.5


@pytest.mark.parametrize("set_name, read_name", [("SYSID_MYGCS", "MAV_GCS_SYSID"),
                                                 ("MAV_GCS_SYSID", "SYSID_MYGCS"),
                                                 ("SR0_EXTRA1", "MAV1_EXTRA1"),
                                                 ("MAV2_POSITION", "SR1_POSITION")])
def test_aliases_share_one_value(gcs, set_name, read_name):
    pv = _set(gcs, set_name, 42, mavlink.MAV_PARAM_TYPE_INT16)
    assert pv[0].param_id == set_name and pv[0].param_value == 42
    assert _read(gcs, read_name)[0].param_value == 42
    assert gcs.vehicle.param(read_name) == 42


def test_integer_parameters_are_rounded(gcs):
    assert _set(gcs, "JS_GAIN_STEPS", 6.7)[0].param_value == 7


def test_non_finite_value_is_refused(gcs):
    assert _set(gcs, "JS_GAIN_MAX", math.nan) == []
    assert gcs.vehicle.param("JS_GAIN_MAX") == 1.0


def test_set_for_another_system_ignored(gcs):
    gcs.send(mavlink.MAVLink_param_set_message(9, 1, b"FS_GCS_TIMEOUT", 9.0,
                                               mavlink.MAV_PARAM_TYPE_REAL32))
    assert gcs.of_type(gcs.poll(), "PARAM_VALUE") == []
    assert gcs.vehicle.param("FS_GCS_TIMEOUT") == 5.0


def test_changed_parameter_announced_on_every_link(vehicle, new_gcs):
    g0 = new_gcs(vehicle)
    g1 = new_gcs(vehicle, link=vehicle.add_link())
    _set(g1, "PILOT_SPEED_UP", 80, mavlink.MAV_PARAM_TYPE_INT16)
    assert g0.of_type(g0.poll(), "PARAM_VALUE")[0].param_value == 80


def test_setting_the_gcs_sysid_changes_who_is_obeyed(gcs, new_gcs):
    _set(gcs, "MAV_GCS_SYSID", 200, mavlink.MAV_PARAM_TYPE_INT16)
    gcs.manual(z=1000)
    assert gcs.vehicle.channel(3) == 1500  # 255 is no longer our GCS
    new_gcs(gcs.vehicle, sysid=200).manual(z=1000)
    assert gcs.vehicle.channel(3) == 1700


def test_failsafe_parameter_set_at_runtime_takes_effect(armed):
    v, g = armed
    _set(g, "FS_PILOT_INPUT", 0, mavlink.MAV_PARAM_TYPE_INT8)
    g.run(6.0, each=g.heartbeat)
    assert v.armed


def test_constructor_overrides_and_unknown_names():
    v = ArduSubVehicle(params={"SYSID_MYGCS": 250, "JS_GAIN_DEFAULT": 0.75})
    assert v.param("MAV_GCS_SYSID") == 250 and v.pilot_gain == 0.75
    with pytest.raises(ValueError, match="JS_GAIN"):
        ArduSubVehicle(params={"JS_GAIN": 0.5})
    with pytest.raises(KeyError):
        v.param("NOPE")


def test_sysid_thismav_set_at_runtime(gcs):
    _set(gcs, "SYSID_THISMAV", 3, mavlink.MAV_PARAM_TYPE_INT16)
    hb = gcs.of_type(gcs.run(1.0), "HEARTBEAT")[-1]
    assert hb.get_srcSystem() == 3
    gcs.manual(z=1000, target=3)
    assert gcs.vehicle.channel(3) == 1700


def test_stream_rate_parameters_exist_for_the_first_four_links(gcs):
    for link in range(4):
        assert _read(gcs, f"MAV{link + 1}_EXTRA1")[0].param_value == 10
        assert _read(gcs, f"SR{link}_EXTRA1")[0].param_value == 10
    assert _read(gcs, "SR4_EXTRA1") == []
