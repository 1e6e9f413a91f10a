"""The vehicle's settings that decide what a failure does, and the profile against the vehicle.

Pure: each function takes the :class:`~gcs.preflight.checks.Observation` (parameters as
read, telemetry at the end of the check) and the profile, and returns one
:class:`~gcs.preflight.checks.Check`. What each ArduSub setting means is from
ArduSub's joystick.cpp / failsafe code as summarised in the project's facts (README,
"Safety"): the pilot-input failsafe acts FS_PILOT_TIMEOUT s after the last MANUAL_CONTROL
or override, the GCS failsafe FS_GCS_TIMEOUT s after the last GCS heartbeat, overrides lapse
after RC_OVERRIDE_TIME s (0 disables them, negative never lapses).
"""

from __future__ import annotations

import math

import numpy as np

from gcs.control.battery import FLOOR_V, usable_report
from gcs.control.feasibility import WU2018_YAW, ReferenceBound, check_initial_error
from gcs.control.predict import BAND_FROM, Prediction, predict_tb, smallest_holding_tb
from gcs.control.trajectory import Trajectory
from gcs.preflight.checks import Check, Observation
from gcs.profile import HoldRef, Profile
from gcs.runtime.build import build_controller, build_reference
from gcs.runtime.targets import change_feasibility

__all__ = ["legs", "pilot_failsafe", "gcs_failsafe", "pilot_gain", "override_time", "battery", "start_depth",
           "start_heading", "envelope", "BATTERY_TOLERANCE_V", "MIN_PILOT_TIMEOUT_S", "ABOVE_SURFACE_M",
           "calibrated_below"]

#: with thrust_voltage: fixed, the battery may differ this much (V) from output.battery_v before it matters:
#: the T200's thrust at a given command changes ~10 % per volt (Blue Robotics' 12/16 V tables)
BATTERY_TOLERANCE_V = 0.5
#: a pilot-input timeout longer than this (s) leaves the last command applied that long
LONG_TIMEOUT_S = 10.0
#: a shorter pilot-input timeout (s) trips on a stall of the link: twice the period of the
#: operator's neutral keep-alive between missions (gcs.runtime.operator.KEEPALIVE_S, 0.5 s)
MIN_PILOT_TIMEOUT_S = 1.0
#: a depth this far above the surface (m) at the start is a ground pressure taken below the
#: surface, not noise: a Bar30 resolves 2 mm and reads a few mm of noise; in air it reads the
#: atmosphere, whose pressure changes 12 Pa (1.2 mm of water) per metre of height, and a
#: vehicle floating at the surface holds its Bar30 below the waterline (depth > 0). 5 cm is
#: over ten times the noise of a Bar30 and under the 0.1-0.3 m of a boot at a useful depth.
#: (ArduPilot SITL's default baro noise, +-0.2 m, is far beyond it: the depth-noise check
#: says so first.)
ABOVE_SURFACE_M = 0.05
#: a hold that starts shallower than this (m) holds the surface: the vehicle (its top ~5 cm above
#: the Bar30) breaks it there, its buoyancy changes with every wave, and the hold bobs
SURFACE_HOLD_M = 0.05


def _missing(name: str, *params: str) -> Check:
    return Check(name, "warn", f"{' / '.join(params)} not read from the vehicle",
                 "check these on the vehicle (QGC parameters): the app cannot tell what a failure does")


def pilot_failsafe(obs: Observation) -> Check:
    """FS_PILOT_INPUT / FS_PILOT_TIMEOUT: what the vehicle does when our commands stop."""
    p = obs.params
    if "FS_PILOT_INPUT" not in p or "FS_PILOT_TIMEOUT" not in p:
        return _missing("failsafe pilot", "FS_PILOT_INPUT", "FS_PILOT_TIMEOUT")
    mode, t = int(p["FS_PILOT_INPUT"]), p["FS_PILOT_TIMEOUT"]
    if mode == 0:
        return Check("failsafe pilot", "warn",
                     "FS_PILOT_INPUT 0 (off): if the app stops (crash, tether cut), the last command stays applied",
                     "set FS_PILOT_INPUT 2 (disarm) or 1 (neutral sticks)")
    what = {1: "sticks neutral, stays armed", 2: "disarm"}.get(mode, f"action {mode}")
    seen = f"FS_PILOT_INPUT {mode} ({what}) {t:g} s after our last command (FS_PILOT_TIMEOUT)"
    if t < MIN_PILOT_TIMEOUT_S:
        return Check("failsafe pilot", "warn", f"{seen}: a link stall that short trips it",
                     "set FS_PILOT_TIMEOUT to 2-3 s")
    if t > LONG_TIMEOUT_S:
        return Check("failsafe pilot", "warn", f"{seen}: the vehicle runs on our last command that long",
                     "set FS_PILOT_TIMEOUT to 2-3 s")
    return Check("failsafe pilot", "ok", seen)


def gcs_failsafe(obs: Observation) -> Check:
    """FS_GCS_ENABLE / FS_GCS_TIMEOUT: what losing this app's heartbeat does (while armed)."""
    p = obs.params
    if "FS_GCS_ENABLE" not in p:
        return _missing("failsafe gcs", "FS_GCS_ENABLE")
    mode = int(p["FS_GCS_ENABLE"])
    t = p.get("FS_GCS_TIMEOUT", math.nan)
    when = f"{t:g} s" if math.isfinite(t) else "FS_GCS_TIMEOUT"
    if mode in (0, 1):
        what = "off" if mode == 0 else "warn only"
        return Check("failsafe gcs", "warn", f"FS_GCS_ENABLE {mode} ({what}): losing our heartbeat does not stop "
                     "the vehicle", "set FS_GCS_ENABLE 2 (disarm) or 3 (depth hold)")
    what = {2: "disarm", 3: "depth hold (ALT_HOLD): the mission ends", 4: "surface: the mission ends"}.get(
        mode, f"action {mode}")
    seen = f"FS_GCS_ENABLE {mode} ({what}) {when} after our last heartbeat (1 Hz)"
    if math.isfinite(t) and t < 2.0:
        return Check("failsafe gcs", "warn", f"{seen}: one lost heartbeat trips it",
                     "set FS_GCS_TIMEOUT to 3-5 s")
    return Check("failsafe gcs", "ok", seen)


def pilot_gain(obs: Observation, profile: Profile) -> Check:
    """The pilot gain MANUAL_CONTROL is scaled by: the app compensates the one it reads."""
    if profile.output.mode == "rc_override":
        return Check("pilot gain", "ok", "not used: RC override has no pilot gain")
    g = obs.tm.pilot_gain
    thr = obs.params.get("JS_THR_GAIN", 1.0)
    thr_text = "" if thr == 1.0 else f", JS_THR_GAIN {thr:g} compensated on throttle"
    if g is not None:
        return Check("pilot gain", "ok", f"PilotGain {g.value:g} (streamed): compensated in every command{thr_text}")
    default = obs.params.get("JS_GAIN_DEFAULT")
    if default is None:
        return Check("pilot gain", "warn", "no PilotGain message and JS_GAIN_DEFAULT not read: the app assumes 0.5",
                     "check JS_GAIN_DEFAULT on the vehicle; a wrong gain scales every thrust the app asks for")
    return Check("pilot gain", "warn", f"no PilotGain message: the app assumes JS_GAIN_DEFAULT {default:g}{thr_text}",
                 "do not change the gain with the joystick buttons: the app would not see it")


def override_time(obs: Observation) -> Check:
    """RC_OVERRIDE_TIME: how long our last command (MANUAL_CONTROL becomes overrides) lasts."""
    t = obs.params.get("RC_OVERRIDE_TIME")
    if t is None:
        return _missing("override timeout", "RC_OVERRIDE_TIME")
    if t == 0:
        return Check("override timeout", "fail", "RC_OVERRIDE_TIME 0: overrides disabled, the vehicle ignores our "
                     "commands", "set RC_OVERRIDE_TIME 3 (s)")
    if t < 0:
        pilot_fs = int(obs.params.get("FS_PILOT_INPUT", 0))
        seen = "RC_OVERRIDE_TIME < 0: our last command never lapses"
        if pilot_fs == 0:
            return Check("override timeout", "fail", f"{seen}, and the pilot-input failsafe is off",
                         "set RC_OVERRIDE_TIME 3 (s) or FS_PILOT_INPUT 2")
        return Check("override timeout", "warn", f"{seen}; only the pilot-input failsafe ends it",
                     "set RC_OVERRIDE_TIME 3 (s)")
    return Check("override timeout", "ok", f"RC_OVERRIDE_TIME {t:g} s: our last command lapses after that")


def battery(obs: Observation, profile: Profile) -> Check:
    """The battery's voltage (SYS_STATUS) against the thrust model: with
    ``output.thrust_voltage: reported`` the model follows it (``output.battery_v`` is only the
    fallback); with ``fixed`` it should match ``output.battery_v``."""
    b = obs.tm.battery
    out = profile.output
    assumed = out.battery_v
    follows = out.thrust_voltage == "reported"
    if b is None or not usable_report(b.value.voltage_v):
        what = "no battery voltage (SYS_STATUS)" if b is None else \
            f"no usable battery voltage (SYS_STATUS reports {b.value.voltage_v:g} V)"
        if follows:
            return Check("battery", "warn", f"{what}: the thrust model uses output.battery_v {assumed:g} V until "
                         "the vehicle reports one", "check the battery by hand and its monitor (BATT_MONITOR)")
        return Check("battery", "warn", what, f"check the battery by hand: the profile assumes {assumed:g} V")
    v = b.value.voltage_v
    left = f", {b.value.remaining_pct}% left" if b.value.remaining_pct >= 0 else ""
    if follows:
        seen = f"{v:.2f} V{left}; the thrust model follows the reported voltage"
        if v < FLOOR_V:
            return Check("battery", "warn", f"{seen}, clamped to {FLOOR_V:g} V (the T200 tables end there): the "
                         "thrusters give less than the model assumes", "charge or swap the battery")
    else:
        seen = f"{v:.1f} V{left}; the profile assumes {assumed:g} V (output.battery_v, thrust_voltage: fixed)"
        if abs(v - assumed) > BATTERY_TOLERANCE_V:
            set_v = min(16.0, max(12.0, round(v, 1)))
            return Check("battery", "warn", f"{seen}: thrust per command differs from the allocation's curve",
                         f"set output.thrust_voltage: reported (or output.battery_v: {set_v:g}) in the profile, "
                         "or charge/swap the battery")
    if 0 <= b.value.remaining_pct < 20:
        return Check("battery", "warn", seen, "charge the battery before the dive")
    return Check("battery", "ok", seen)


def _depth_now(obs: Observation, profile: Profile) -> tuple[float, str] | None:
    src = profile.mission.depth_source
    d = obs.tm.depth.get(src)
    if d is not None:
        return d.value, src
    for name, s in sorted(obs.tm.depth.items()):
        return s.value, name
    return None


def _eta_now(obs: Observation, profile: Profile) -> np.ndarray:
    eta = np.zeros(6)
    d = _depth_now(obs, profile)
    if d is not None:
        eta[2] = d[0]
    a = obs.tm.attitude
    if a is not None:
        eta[3], eta[4], eta[5] = a.value.roll_rad, a.value.pitch_rad, a.value.yaw_rad
    return eta


def _start(obs: Observation, profile: Profile, axis: str, i: int, now: float) -> Check:
    """The measured initial error on ``axis`` against the trajectory's start, and whether the
    SMC-FT's t_b is reachable from it within the axis' tau_limit (the mission's own test)."""
    name = f"start {'depth' if axis == 'z' else 'heading'}"
    if axis not in profile.controller.axes or getattr(profile.trajectory, axis) is None:
        return Check(name, "ok", f"{axis} not flown by this profile")
    eta = _eta_now(obs, profile)
    ref = build_reference(profile, eta)  # anchored here, as the mission anchors at its first sample
    target = float(ref.sample(0.0)[0][i])
    e0 = float(eta[i] - target)
    if axis == "yaw":
        e0 = math.remainder(e0, 2.0 * math.pi)
        seen = f"heading {round(math.degrees(now)) % 360}°, trajectory starts at {round(math.degrees(target)) % 360}°"
    else:
        seen = f"depth {now:.2f} m, trajectory starts at {target:.2f} m"
    c = profile.controller
    if c.type != "smcft" or c.t_b_s is None:
        return Check(name, "ok", f"{seen} ({c.type}: no convergence time to check)")
    bound = ReferenceBound.over(ref[i], 0.0, c.t_b_s)
    measured = obs.measured.get("heading") if axis == "yaw" else None
    f = check_initial_error(axis, e0, c.t_b_s, float(c.tau_limit[i]), reference=bound, alpha0=c.tbg.alpha0,
                            delta=c.tbg.delta, model=None if measured is None else measured.fit.model)
    if f.feasible:
        if axis != "yaw":
            return Check(name, "ok", f"{seen}: {f.message}")
        return _predicted(name, seen, f.message, obs, profile, e0, ref[i])
    why, _, hint = f.message.partition(": choose ")
    if not hint:  # the reference alone is more than the clamp allows, whatever t_b
        key = "z" if axis == "z" else "yaw"
        return Check(name, "fail", f"{seen}: {why}",
                     f"raise controller.tau_limit.{key} or give the trajectory a smaller amplitude or a longer period")
    return Check(name, "fail", f"{seen}: {why}", f"choose {hint}")


def _predicted(name: str, seen: str, reach: str, obs: Observation, profile: Profile, e0: float,
               ref: Trajectory) -> Check:
    """The heading's t_b against the plant this vehicle showed in an earlier run: the
    profile's controller flown on the fitted model (:mod:`gcs.control.predict`). Without a
    measurement, the nominal plant's open-loop line and how to get one."""
    m = obs.measured.get("heading")
    key_note = "" if obs.hardware_uid else (f"; kept under sysid {obs.vehicle_sysid}: the vehicle reports no "
                                            "hardware id, so every vehicle with that sysid shares it")
    if m is None:
        why = f"; {obs.measured_problem}" if obs.measured_problem else ""
        return Check(name, "ok", f"{seen}: {reach} (nominal plant: no turn measured on this vehicle yet{why})")
    c = profile.controller
    tb = float(c.t_b_s or 0.0)
    rate = float(profile.loop.rate_hz)

    def fly(t_b: float) -> Prediction:
        return predict_tb(build_controller(c, t_b), m.fit.model, e0, t_b, rate_hz=rate, delay_s=m.fit.delay_s,
                          reference=ref)

    p = fly(tb)
    nominal = m.fit.model.quadratic_damping / WU2018_YAW.quadratic_damping
    plant = (f"this vehicle's measured yaw (D_q {m.fit.model.quadratic_damping:.3g} N·m per (rad/s)^2, "
             f"{nominal:.1f}x the nominal; dead time {m.fit.delay_s * 1000:.0f} ms; {m.source()}{key_note})")
    if p.holds:
        return Check(name, "ok", f"{seen}: t_b = {tb:g} s holds on {plant}: predicted {math.degrees(p.max_after):.2f}° "
                                 f"at most from {BAND_FROM:g} t_b")
    best = smallest_holding_tb(fly, tb)
    band_deg = math.degrees(p.band)
    inside = "never" if math.isinf(p.in_band_from_s) else f"from {p.in_band_from_s:.1f} s"
    what = (f"{seen}: t_b = {tb:g} s cannot hold on {plant}: predicted {math.degrees(p.error_at_tb):.1f}° off at "
            f"t_b, {math.degrees(p.max_after):.1f}° at most after {BAND_FROM * tb:g} s, inside {band_deg:g}° {inside}")
    if math.isinf(best):
        return Check(name, "fail", what, "turn towards the reference first, or re-tune the heading gains for this "
                                         f"vehicle (gcs vehicle forget {m.key} drops the measurement)")
    return Check(name, "fail", what, f"choose t_b >= {best:g} s (--tb {best:g}) or turn towards "
                                     f"the reference first (gcs vehicle forget {m.key} drops the measurement)")


def calibrated_below(obs: Observation, depth_m: float, source: str) -> tuple[str, str] | None:
    """(seen, action) when ``depth_m`` from ``source`` is above the surface beyond the noise
    (``ABOVE_SURFACE_M``): the ground pressure it is measured from was taken below the surface.

    ArduSub takes its ground pressure where it is powered on unless one was saved
    (AP_Baro::calibrate(false) at boot, ArduSub/system.cpp), and re-zeros only when its own
    primary barometer reads above it (Sub::read_barometer), announcing that at most every
    10 s: a boot or reboot at depth, then the vehicle brought up, reads negative here.
    """
    if not depth_m < -ABOVE_SURFACE_M:
        return None
    url = obs.link if obs.link.split(":", 1)[0] in ("tcp", "udpin", "udpout", "udp") else "URL"
    seen = (f"depth {depth_m:.2f} m ({source}): above the surface, so the pressure sensors were calibrated "
            f"{-depth_m:.2f} m below it (a boot or reboot at depth)")
    action = (f"at the surface and disarmed, run gcs calibrate-surface --connect {url} "
              "(or power-cycle the vehicle at the surface)")
    return seen, action


def start_depth(obs: Observation, profile: Profile) -> Check:
    d = _depth_now(obs, profile)
    if "z" in profile.controller.axes and d is None:
        return Check("start depth", "warn", "no depth measured", "see the depth source's signal line")
    below = calibrated_below(obs, d[0], d[1]) if d is not None else None
    if below is not None:
        return Check("start depth", "fail", *below)
    legs = profile.mission.legs
    if (d is not None and d[0] < SURFACE_HOLD_M and isinstance(profile.trajectory.z, HoldRef)
            and not (legs and legs[0].depth is not None)):
        return Check("start depth", "warn", f"depth {d[0]:.2f} m ({d[1]}): a hold here holds the surface, where "
                     "the vehicle's buoyancy changes as it breaks it and it bobs",
                     "dive first (in the TUI t: depth=0.5), or give mission.legs a first depth")
    return _start(obs, profile, "z", 2, d[0] if d else 0.0)


def start_heading(obs: Observation, profile: Profile) -> Check:
    a = obs.tm.attitude
    if "yaw" in profile.controller.axes and a is None:
        return Check("start heading", "warn", "no ATTITUDE measured", "see the ATTITUDE signal line")
    return _start(obs, profile, "yaw", 5, a.value.yaw_rad if a else 0.0)


def envelope(obs: Observation, profile: Profile) -> Check:
    """The vehicle's depth now inside the profile's depth envelope (safety.min/max_depth_m)."""
    s = profile.safety
    d = _depth_now(obs, profile)
    env = f"[{s.min_depth_m:g}, {s.max_depth_m:g}] m (safety.min_depth_m, safety.max_depth_m)"
    if d is None:
        return Check("envelope", "warn", f"no depth to compare with {env}", "see the depth source's signal line")
    depth, src = d
    if s.min_depth_m <= depth <= s.max_depth_m:
        return Check("envelope", "ok", f"depth {depth:.2f} m ({src}) inside {env}")
    below = calibrated_below(obs, depth, src)
    if below is not None:
        return Check("envelope", "fail", f"depth {depth:.2f} m ({src}) outside {env}: the pressure sensors were "
                     "calibrated below the surface", below[1])
    return Check("envelope", "fail", f"depth {depth:.2f} m ({src}) outside {env}",
                 "bring the vehicle inside the envelope, or check the envelope and the surface pressure calibration")


def legs(obs: Observation, profile: Profile) -> Check:
    """The profile's ``mission.legs``: each leg's change of target (from the measured start,
    then from the leg before) reachable by its t_b within tau_limit (SMC-FT, nominal plant,
    :func:`check_initial_error`); the first one that is not is named with the t_b it needs."""
    c = profile.controller
    if not profile.mission.legs:
        return Check("legs", "ok", "none in this profile")
    if c.type != "smcft":
        return Check("legs", "ok", f"{len(profile.mission.legs)} legs ({c.type}: each a t_b-long smooth reference)")
    at = [float(v) for v in _eta_now(obs, profile)]  # where each change of target starts (m, rad)
    tb = float(c.t_b_s or 0.0)
    for n, leg in enumerate(profile.mission.legs):
        tb = leg.t_b_s if leg.t_b_s is not None else tb
        for i, v in ((2, leg.depth), (5, leg.heading_rad)):
            if v is None:
                continue
            f = change_feasibility(profile, i, at[i], v, tb)
            if not f.feasible:
                return Check("legs", "fail", f"leg {n} (at {leg.at_s:g} s): {f.message.partition(': choose ')[0]}",
                             f"give mission.legs[{n}] a larger t_b_s, or a nearer target")
            at[i] = v
    return Check("legs", "ok", f"{len(profile.mission.legs)} legs, each reachable by its t_b")
