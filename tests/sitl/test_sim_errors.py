"""The simulator's parameter errors are its own kind, and the app's profile still words them as one line."""

from __future__ import annotations

import pytest
from pydantic import ValidationError

from gcs.profile import ProfileError, parse_profile
from sitl.param_types import ERROR_KIND
from sitl.params import SensorParams, VehicleParams


def test_an_unknown_key_is_the_simulators_error_not_the_apps():
    with pytest.raises(ValidationError) as info:
        VehicleParams(masss=12.0)
    (err,) = info.value.errors()
    assert err["type"] == ERROR_KIND != "profile"
    assert err["ctx"]["at"] == ("masss",)
    assert err["msg"].startswith("unknown key (expected one of: ") and err["msg"].endswith("; did you mean 'mass'?")


def test_the_simulators_own_from_dict_names_the_key_path():
    with pytest.raises(ValueError, match=r"^sim\.sensors\.bogus: unknown key \(expected one of: .*\)$"):
        SensorParams.from_dict({"bogus": 1}, "sim.sensors")


def test_the_profile_shows_the_simulators_unknown_key_as_worded():
    """One line naming the key path, the simulator's words unchanged (no ", got ..." added)."""
    data = {"controller": {"type": "pid", "pid": {"kp": {"z": 1, "roll": 1, "yaw": 1}, "ki": 0, "kd": 0}},
            "trajectory": {"z": {"type": "constant", "value": 0.5}, "roll": {"type": "constant", "value_deg": 0},
                           "yaw": {"type": "constant", "value_deg": 90}},
            "sim": {"vehicle": {"masss": 12.0}}}
    with pytest.raises(ProfileError) as info:
        parse_profile(data)
    text = str(info.value)
    assert "\n" not in text
    assert text.startswith("<profile>: sim.vehicle.masss: unknown key (expected one of: ")
    assert text.endswith("; did you mean 'mass'?")
