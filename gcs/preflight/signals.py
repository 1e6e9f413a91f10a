"""The messages a profile needs, and whether the vehicle sends them at the rate asked.

:func:`needs` lists what a mission on the profile asks for, the same table the mission
sends (:func:`gcs.runtime.build.stream_rates_hz`), with the least rate each can fly on. The
pre-dive check asks for each of them, and for every depth source besides
(the alternatives an operator can switch to), at that rate, measures what arrives, and
restores what was there before (:mod:`gcs.preflight.observe`). Pure functions here.
"""

from __future__ import annotations

from dataclasses import dataclass

from gcs.link.codec import mavlink
from gcs.preflight.checks import Check, Observation, Probe
from gcs.profile import Profile
from gcs.runtime.build import DEPTH_MSG_IDS, DEPTH_RATE_HZ, IMU_MSG_IDS, IMU_RATE_HZ, stream_rates_hz
from gcs.vehicle import DEPTH_SOURCES

__all__ = ["Need", "needs", "probe_rates", "signal_checks", "positioning", "OK_SHARE"]

#: a rate counts as had when it reaches this share of the asked rate (less half a hertz for
#: the counting of slow streams over a short window)
OK_SHARE = 0.85
#: the IMU messages estimator.imu can name
IMU_MESSAGES = ("RAW_IMU", "SCALED_IMU2")


@dataclass(frozen=True)
class Need:
    """A message the mission asks for: at ``asked_hz``; below ``min_hz`` it cannot fly on it
    (0: it flies without, e.g. logging only); ``role`` says what for."""

    name: str
    asked_hz: float
    min_hz: float
    role: str


def _source_message(source: str) -> str:
    return source.upper()


def needs(profile: Profile) -> list[Need]:
    """What a mission on ``profile`` asks the vehicle for (Session.assert_streams and the
    mission's extras), with the least rate each can fly on: a fresh sample well inside the
    supervisor's staleness limit (two per ``safety.*_stale_s``)."""
    s = profile.safety
    axes = profile.controller.axes
    src = profile.mission.depth_source
    e = profile.estimator
    imu = e.imu if e.depth == "kalman" and e.imu != "none" else None
    xy = any(a in axes for a in ("x", "y"))
    asked = {mavlink.mavlink_map[i].msgname: hz for i, hz in stream_rates_hz(
        profile.loop.rate_hz, profile.loop.trigger, DEPTH_MSG_IDS[src], xy,
        None if imu is None else IMU_MSG_IDS[imu]).items()}
    sample = profile.loop.trigger == "sample"
    out = [Need("ATTITUDE", asked["ATTITUDE"], 2.0 / s.attitude_stale_s,
                "attitude, loop trigger" if sample else "attitude")]
    depth = _source_message(src)
    out.append(Need(depth, asked[depth], 2.0 / s.depth_stale_s if "z" in axes else 0.0,
                    "depth (mission.depth_source)"))
    out.append(Need("SERVO_OUTPUT_RAW", asked["SERVO_OUTPUT_RAW"], 0.0, "thruster outputs, logged"))
    out.append(Need("SYS_STATUS", asked["SYS_STATUS"], 0.0, "battery and sensor health"))
    if xy and src != "local_position_ned":
        out.append(Need("LOCAL_POSITION_NED", asked["LOCAL_POSITION_NED"], 2.0 / s.depth_stale_s, "x/y position"))
    if imu is not None:
        out.append(Need(imu.upper(), asked[imu.upper()], 0.0, "IMU for the depth filter (estimator.imu)"))
    return out


def probe_rates(profile: Profile) -> dict[str, float]:
    """Message name -> Hz to ask for during the check: the needs, every depth source and both
    IMUs (the alternatives, and what another profile checked on the same observation needs)."""
    rates = {n.name: n.asked_hz for n in needs(profile)}
    for src in DEPTH_SOURCES:
        rates.setdefault(_source_message(src), DEPTH_RATE_HZ)
    for imu in IMU_MESSAGES:
        rates.setdefault(imu, IMU_RATE_HZ)
    return rates


def _had(p: Probe | None) -> float:
    return 0.0 if p is None else p.rate_hz


def _is_ok(rate_hz: float, asked_hz: float) -> bool:
    return rate_hz >= OK_SHARE * asked_hz - 0.5


def _alternatives(obs: Observation, missing: str) -> str:
    """The depth sources that did arrive at their asked rate, best first, as a hint."""
    had = [(p.rate_hz, src) for src in DEPTH_SOURCES
           if (p := obs.probes.get(_source_message(src))) is not None and src.upper() != missing
           and _is_ok(p.rate_hz, p.asked_hz)]
    had.sort(reverse=True)
    return " or ".join(f"{src} ({hz:.0f} Hz)" for hz, src in had)


def _why_missing(name: str) -> str:
    return " (stock vehicle, no DVL: the EKF has no position)" if name == "LOCAL_POSITION_NED" else ""


def signal_check(obs: Observation, need: Need) -> Check:
    """One needed message: measured rate against asked and least rates, and what to use instead."""
    p = obs.probes.get(need.name)
    rate = _had(p)
    label = f"signal {need.name}"
    fought = p is not None and p.changed_under_us
    seen = f"{rate:.1f} Hz measured, {need.asked_hz:g} Hz asked ({need.role})"
    if _is_ok(rate, need.asked_hz):
        return Check(label, "ok", seen)
    if fought:  # what it can be had at is unknown while someone else sets it: see the stations line
        return Check(label, "warn", f"{seen}; another station changed its rate during the check",
                     "see 'stations': the mission re-asks its rates, but a tug of war costs samples")
    critical = need.min_hz > 0
    if rate <= 0.0:
        seen = f"no {need.name}{_why_missing(need.name)} although asked for {need.asked_hz:g} Hz ({need.role})"
        if need.role.startswith("depth"):
            alt = _alternatives(obs, need.name)
            action = f"set mission.depth_source: {alt}" if alt else "no depth source arrives: check the pressure sensor"
        elif need.role.startswith("IMU"):
            other = "raw_imu" if need.name == "SCALED_IMU2" else "scaled_imu2"
            action = f"set estimator.imu: {other}, or estimator.depth: differentiator"
        else:
            action = "the mission runs without it; check the vehicle's stream settings"
        return Check(label, "fail" if critical else "warn", seen, action)
    if critical and rate < need.min_hz:
        return Check(label, "fail", f"{seen}: below the {need.min_hz:g} Hz the mission needs",
                     "check the link's bandwidth (baud rate, other streams) and the vehicle's stream limits")
    return Check(label, "warn", f"{seen}: slower than asked",
                 "the mission flies on it, degraded; check the link's bandwidth and the vehicle's stream limits")


def signal_checks(obs: Observation, profile: Profile) -> list[Check]:
    """One line per message the profile needs (:func:`needs`); a position needed only for x/y
    is the :func:`positioning` line."""
    depth = _source_message(profile.mission.depth_source)
    return [signal_check(obs, n) for n in needs(profile) if n.name != "LOCAL_POSITION_NED" or n.name == depth]


def positioning(obs: Observation, profile: Profile) -> Check:
    """LOCAL_POSITION_NED (a DVL or other positioning) present or not, and whether the profile needs it."""
    rate = _had(obs.probes.get("LOCAL_POSITION_NED"))
    xy = [a for a in profile.controller.axes if a in ("x", "y")]
    if rate > 0:
        return Check("positioning", "ok", f"LOCAL_POSITION_NED at {rate:.0f} Hz (the vehicle has a position)")
    if xy:
        return Check("positioning", "fail", f"no LOCAL_POSITION_NED (stock vehicle, no DVL); the profile flies "
                     f"{' and '.join(xy)}", "fit a DVL (or other positioning), or take x and y out of controller.axes")
    return Check("positioning", "ok", "none (stock vehicle, no DVL); not needed: this profile flies "
                 + ", ".join(profile.controller.axes))

