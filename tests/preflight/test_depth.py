"""The 'depth sensor' line: each depth source's rate, new values, noise and offset over the
watch window, against the simulator's known settings, and the verdicts (a noisy Bar30 fails
and names the quieter source; the stock vehicle passes)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from gcs.preflight import refusal, run_checks
from gcs.preflight.checks import DepthSeries, Observation
from gcs.preflight.depth import depth_sensor, measure, offset_m
from gcs.profile import load_profile
from sitl.params import GRAVITY_M_S2

from .conftest import BOOTED, TUNED, check, tuned

#: the vehicle resting on a floor at 0.5 m (negatively buoyant): its depth does not move
RESTING = {"sim__floor_depth_m": 0.5, "sim__initial_depth_m": 0.5, "sim__vehicle": {"buoyancy_offset_n": -20.0}}


def test_a_0_2_m_bar30_fails_and_names_the_quieter_ekf_depth():
    res = check(tuned(sim__depth_noise_m=0.2))  # ArduPilot SITL's default baro-2 noise, +-0.2 m
    c = res.line("depth sensor")
    assert c.level == "fail", c.line()
    assert c.seen.startswith("scaled_pressure2: noise") and "the whole of the 2 cm depth band" in c.seen
    assert "global_position_int is quieter" in c.seen
    assert c.action.startswith("--set mission.depth_source=global_position_int")
    # the simulated EKF filters 7 cm of Bar30 noise to ~1 cm: quieter, still too noisy, and it says so
    assert "it too is above the 3.3 mm this band needs" in c.action
    assert refusal(res.checks) is not None


def test_a_noisy_bar30_with_a_good_ekf_depth_passes_on_the_set_it_names():
    noisy = tuned(sim__depth_noise_m=0.03)  # 1.1 cm a published value: fails; the EKF's ~3 mm does not
    res = check(noisy)
    c = res.line("depth sensor")
    assert c.level == "fail" and c.action.startswith("--set mission.depth_source=global_position_int"), c.line()
    assert "it too" not in c.action
    switched = run_checks(res.obs, tuned(sim__depth_noise_m=0.03, mission__depth_source="global_position_int"))
    line = next(x for x in switched if x.name == "depth sensor")
    assert line.level == "ok", line.line()


def test_a_bar30_between_half_and_the_whole_band_warns():
    c = check(tuned(**RESTING, sim__depth_noise_m=0.012)).line("depth sensor")  # 4.2 mm a published value
    assert c.level == "warn" and "more than half of the 2 cm depth band" in c.seen, c.line()
    assert c.action.startswith("--set mission.depth_source=global_position_int")


def test_the_stock_vehicle_passes_with_10_new_values_a_second_in_50_hz_messages():
    res = check(tuned())
    c = res.line("depth sensor")
    assert c.level == "ok", c.line()
    sp2 = measure(res.obs.depth_series["scaled_pressure2"])
    # ArduSub's barometer.update() at 10 Hz: 10 new values/s whatever the stream rate
    assert sp2.message_hz == pytest.approx(50.0, rel=0.05)
    assert sp2.new_hz == pytest.approx(10.0, abs=1.0)
    assert "10 new values/s in 50 Hz messages" in c.seen


def test_measured_rates_and_noise_match_the_simulators_settings():
    """At rest: a published Bar30 value is the mean of 8 conversions, each with the noise and the
    10 Pa quantisation; GLOBAL_POSITION_INT comes at the asked 50 Hz; the sources agree (the
    EKF's depth is pulled to the same Bar30)."""
    sigma = 0.004
    res = check(tuned(**RESTING, sim__depth_noise_m=sigma))
    q_m = 10.0 / (1000.0 * GRAVITY_M_S2)
    expected = math.sqrt((sigma**2 + q_m**2 / 12.0) / 8.0)
    sp2 = measure(res.obs.depth_series["scaled_pressure2"])
    assert sp2.noise_m == pytest.approx(expected, rel=0.3)
    assert sp2.new_hz == pytest.approx(10.0, abs=1.0) and sp2.message_hz == pytest.approx(50.0, rel=0.05)
    gpi = measure(res.obs.depth_series["global_position_int"])
    assert gpi.message_hz == pytest.approx(50.0, rel=0.05)
    off = offset_m(res.obs.depth_series["global_position_int"], res.obs.depth_series["scaled_pressure2"])
    assert off is not None and abs(off[0]) < 0.005
    # ten times the noise: ten times the figure
    loud = measure(check(tuned(**RESTING, sim__depth_noise_m=10 * sigma)).obs.depth_series["scaled_pressure2"])
    assert loud.noise_m == pytest.approx(10 * sigma / math.sqrt(8.0), rel=0.3)


# -- pure: hand-made windows ------------------------------------------------------------------

def _obs(**series: tuple[list[float], list[float]]) -> Observation:
    obs = Observation(link="test", our_sysid=255, heard_vehicle=True)
    obs.depth_series = {k: DepthSeries(k, tuple(t), tuple(z)) for k, (t, z) in series.items()}
    return obs


def _bar30(offset: float = 0.0, n: int = 80, every: int = 5) -> tuple[list[float], list[float]]:
    """50 Hz messages carrying a new value every ``every`` of them (a quiet sensor, 0.3 mm)."""
    t = [30.0 + 0.02 * k for k in range(n)]
    z = [0.5 + offset + 0.0003 * math.sin(1.7 * (k // every)) for k in range(n)]
    return t, z


def test_a_differentiator_at_50_hz_on_10_new_values_warns_and_names_the_kalman_filter():
    prof = load_profile(TUNED, overrides={**BOOTED, "estimator.depth": "differentiator"})
    c = depth_sensor(_obs(scaled_pressure2=_bar30()), prof)
    assert c.level == "warn" and "new values/s in 50 Hz messages" in c.seen and "needs 25" in c.seen, c.line()
    assert "estimator.depth: kalman" in c.action
    assert depth_sensor(_obs(scaled_pressure2=_bar30(every=1)), prof).level == "ok"
    assert depth_sensor(_obs(scaled_pressure2=_bar30()), load_profile(TUNED, overrides=BOOTED)).level == "ok"


def test_sources_that_disagree_by_more_than_5_cm_warn():
    prof = load_profile(TUNED, overrides=BOOTED)
    agree = depth_sensor(_obs(scaled_pressure2=_bar30(), global_position_int=_bar30(0.02, every=1)), prof)
    assert agree.level == "ok", agree.line()
    c = depth_sensor(_obs(scaled_pressure2=_bar30(), global_position_int=_bar30(0.08, every=1)), prof)
    assert c.level == "warn" and "global_position_int reads +8.0 cm from scaled_pressure2" in c.seen, c.line()


def test_a_stuck_bar30_warns():
    t = [30.0 + 0.02 * k for k in range(80)]
    c = depth_sensor(_obs(scaled_pressure2=(t, [0.5] * 80)), load_profile(TUNED, overrides=BOOTED))
    assert c.level == "warn" and "the same value in all 80 messages" in c.seen, c.line()


def test_a_raw_sensors_noise_ignores_the_vehicles_own_motion():
    """A 10 Hz Bar30 of 2 mm noise on a vehicle that rises, accelerating, and stops at the
    surface mid-window: the noise is still about 2 mm (a parabola over the window would call
    the stop noise); the EKF's depth is judged about the window's trend."""
    rng = np.random.default_rng(4)
    t = [30.0 + 0.02 * k for k in range(80)]
    truth = [max(0.0, 0.1 - 0.1 * (tk - 30.0) - 0.05 * (tk - 30.0) ** 2) for tk in t]  # 0.1 m/s^2
    held = [truth[5 * (k // 5)] for k in range(80)]
    noise = rng.standard_normal(16) * 0.002
    z = [held[k] + noise[k // 5] for k in range(80)]
    st = measure(DepthSeries("scaled_pressure2", tuple(t), tuple(z)))
    assert st.noise_m == pytest.approx(0.002, rel=0.4)
    ekf = measure(DepthSeries("global_position_int", tuple(t), tuple(z)))
    assert ekf.noise_m > 2 * st.noise_m  # the stop is in the EKF source's trend residual
