"""What each panel shows, as small frozen values built from the runtime's state.

The panels (:mod:`gcs.tui.widgets`) hold one of these in a reactive and redraw when it
changes; the builders here only read the session, the mission and the profile, so they
are pure (time comes in as an argument) and the app calls them from one refresh timer.
Angles are shown in degrees, heading wrapped to [0, 360).
"""

from __future__ import annotations

import math
from collections import deque
from collections.abc import Iterable
from dataclasses import dataclass
from typing import SupportsFloat

from gcs.control.battery import CEILING_V, FLOOR_V, usable_report
from gcs.profile import Profile
from gcs.runtime.mission import Mission
from gcs.runtime.session import Session
from gcs.runtime.streams import StreamGuard, stream_rates
from gcs.tui.edits import CONTROLLER_LABELS, label

X, Y, Z, ROLL, PITCH, YAW = range(6)
NAN = math.nan

__all__ = [
    "LinkView", "TelemetryView", "ControllerView", "LoopView", "SafetyView",
    "RateMeter", "link_view", "telemetry_view", "controller_view", "loop_view", "safety_view",
    "heading_deg", "wrap_deg", "STREAM_LABELS", "stream_low",
]


def stream_low(seen_hz: float, requested_hz: float) -> bool:
    """A stream arriving under the guard's fraction of its requested rate (shown in red)."""
    return seen_hz < StreamGuard.LOW_FRACTION * requested_hz


def heading_deg(yaw_rad: float) -> float:
    """Yaw (rad, NED) as a compass heading in [0, 360) degrees."""
    return math.degrees(yaw_rad) % 360.0 if math.isfinite(yaw_rad) else NAN


def wrap_deg(angle_deg: float) -> float:
    """An angle difference in degrees wrapped to [-180, 180)."""
    return (angle_deg + 180.0) % 360.0 - 180.0 if math.isfinite(angle_deg) else NAN


class RateMeter:
    """Events per second of a counter over the last ``window_s`` of clock time.

    ``update(t_s, count)`` with the clock's time (simulated time in a lock-step run, so the
    rate is what the vehicle and the loop experience, not the wall).
    """

    def __init__(self, window_s: float = 2.0) -> None:
        self.window_s = window_s
        self._samples: deque[tuple[float, float]] = deque()

    def update(self, t_s: float, count: float) -> float:
        s = self._samples
        if s and (t_s < s[-1][0] or count < s[-1][1]):  # a new mission or session: start over
            s.clear()
        s.append((t_s, count))
        while len(s) > 2 and s[-1][0] - s[1][0] >= self.window_s:
            s.popleft()
        return self.rate()

    def rate(self) -> float:
        s = self._samples
        if len(s) < 2 or s[-1][0] <= s[0][0]:
            return NAN
        return (s[-1][1] - s[0][1]) / (s[-1][0] - s[0][0])

    def reset(self) -> None:
        self._samples.clear()


@dataclass(frozen=True)
class LinkView:
    state: str = "not connected"  #: "connecting", "connected", "no link: ..."
    connected: bool = False
    transport: str = ""
    heartbeat_age_s: float = NAN
    armed: bool = False
    mode: str = "-"
    battery_v: float = NAN
    rx_rate_hz: float = NAN
    tx: int = 0
    bad_bytes: int = 0
    foreign: int = 0
    other_gcs: int = 0
    #: (short name, seen Hz, requested Hz) per message the loop asked a rate for
    streams: tuple[tuple[str, float, float], ...] = ()
    stations: tuple[str, ...] = ()  #: the other stations heard on the link (their heartbeats)


@dataclass(frozen=True)
class TelemetryView:
    depth_m: float = NAN
    depth_d_m: float = NAN
    depth_err_m: float = NAN
    heading_deg: float = NAN
    heading_d_deg: float = NAN
    heading_err_deg: float = NAN
    roll_deg: float = NAN
    roll_d_deg: float = NAN
    roll_err_deg: float = NAN
    phase: str = "idle"
    t_s: float = NAN
    duration_s: float = NAN
    model_v: float = NAN  #: the battery voltage the thrust model (T200 curve) uses (V)
    model_source: str = ""  #: "reported", "fallback" (output.battery_v) or "fixed"


def thrust_model_v(session: Session, mission: Mission | None, profile: Profile) -> tuple[float, str]:
    """The voltage (V) the thrust model uses and where it comes from: the mission's, or
    before one what it would start at (the latest report, clamped to the tables, or
    output.battery_v)."""
    if mission is not None and mission.stats.steps > 0:
        tv = mission.stages.voltage
        return tv.model_v, tv.source
    out = profile.output
    if out.thrust_voltage == "fixed":
        return out.battery_v, "fixed"
    b = session.vehicle.tm.battery
    if b is not None and usable_report(b.value.voltage_v):
        return min(max(b.value.voltage_v, FLOOR_V), CEILING_V), "reported"
    return out.battery_v, "fallback"


@dataclass(frozen=True)
class ControllerView:
    label: str = "-"
    tb_s: float | None = None
    differentiator: str = "-"
    t_since_t0_s: float = NAN
    xi: float = NAN
    alpha_z: float = NAN
    alpha_yaw: float = NAN
    s_r_z: float = NAN
    s_r_yaw: float = NAN
    tau_z_n: float = NAN
    tau_roll_nm: float = NAN
    tau_yaw_nm: float = NAN
    coefficients: tuple[float, ...] = (0.0,) * 6
    live: bool = False


@dataclass(frozen=True)
class LoopView:
    rate_hz: float = NAN
    target_hz: float = NAN
    latency_p50_ms: float = NAN
    deadline_misses: int = 0
    steps: int = 0
    saturated: bool = False


@dataclass(frozen=True)
class SafetyView:
    alarm: bool = False
    text: str = "SAFETY ok"


#: short names of the streamed messages, for the Link panel's rates line
STREAM_LABELS = {"ATTITUDE": "ATT", "SCALED_PRESSURE2": "SP2", "SCALED_PRESSURE": "SP1", "GLOBAL_POSITION_INT": "GPI",
                 "VFR_HUD": "HUD", "LOCAL_POSITION_NED": "LPOS", "SERVO_OUTPUT_RAW": "SRV", "SYS_STATUS": "SYS",
                 "SCALED_IMU2": "IMU2", "RAW_IMU": "IMU"}


def link_view(session: Session, rx_rate_hz: float, state: str) -> LinkView:
    """The link & vehicle panel from a :class:`gcs.runtime.session.Session`."""
    v = session.vehicle
    tm = v.tm
    st = session.link.stats
    now = session.clock.now()
    bat = tm.battery.value.voltage_v if tm.battery is not None else NAN
    return LinkView(
        state=state,
        connected=bool(session.connected),
        transport=str(getattr(session.link.transport, "description", "") or ""),
        heartbeat_age_s=v.heartbeat_age(),
        armed=bool(tm.armed),
        mode=tm.mode_name,
        battery_v=float(bat) if bat is not None else NAN,
        rx_rate_hz=rx_rate_hz,
        tx=st.tx,
        bad_bytes=st.bad_bytes,
        foreign=st.foreign,
        other_gcs=len(st.other_gcs),
        streams=tuple((STREAM_LABELS.get(r.name, r.name[:6]), r.seen_hz, r.requested_hz)
                      for r in stream_rates(v, now).values()),
        stations=tuple(s.describe() for s in session.link.stations.active(now)),
    )


def _f(x: object) -> float:
    """``x`` as a float, NaN if it is not a number (a missing sample)."""
    if not isinstance(x, SupportsFloat | str):
        return NAN
    try:
        return float(x)
    except ValueError:
        return NAN


def telemetry_view(session: Session, mission: Mission | None, profile: Profile) -> TelemetryView:
    """Measured, desired and error for depth (m), heading and roll (deg).

    During a mission these are the control step's own numbers (what the controller saw);
    before one, the vehicle's latest telemetry with no reference.
    """
    model_v, model_src = thrust_model_v(session, mission, profile)
    if mission is not None and mission.stats.steps > 0:
        s = mission.snapshot
        eta, eta_d, e = s.eta, s.eta_d, s.e
        hd = heading_deg(_f(eta_d[YAW]))
        return TelemetryView(
            depth_m=_f(eta[Z]), depth_d_m=_f(eta_d[Z]), depth_err_m=_f(e[Z]),
            heading_deg=heading_deg(_f(eta[YAW])), heading_d_deg=hd, heading_err_deg=math.degrees(_f(e[YAW])),
            roll_deg=math.degrees(_f(eta[ROLL])), roll_d_deg=math.degrees(_f(eta_d[ROLL])),
            roll_err_deg=math.degrees(_f(e[ROLL])),
            phase=mission.phase, t_s=_f(s.t_s), duration_s=mission.plan.duration_s,
            model_v=model_v, model_source=model_src,
        )
    tm = session.vehicle.tm
    d = session.vehicle.depth(profile.mission.depth_source)
    a = tm.attitude
    return TelemetryView(
        depth_m=_f(d.value) if d is not None else NAN,
        heading_deg=heading_deg(_f(a.value.yaw_rad)) if a is not None else NAN,
        roll_deg=math.degrees(_f(a.value.roll_rad)) if a is not None else NAN,
        phase=mission.phase if mission is not None else "idle",
        duration_s=profile.mission.duration_s,
        model_v=model_v, model_source=model_src,
    )


def controller_view(mission: Mission | None, profile: Profile) -> ControllerView:
    """The running mission's controller, or the profile's choice when none runs."""
    if mission is None or mission.phase not in ("running", "stopping") or mission.stats.steps == 0:
        c = profile.controller
        return ControllerView(label=label(c.type), tb_s=c.t_b_s, differentiator=profile.differentiator.type)
    plan = mission.plan
    flown = mission.profile if isinstance(mission.profile, Profile) else profile
    s = mission.snapshot
    alpha = s.alpha
    s_r = s.s_r
    return ControllerView(
        label=CONTROLLER_LABELS.get(plan.controller_type, plan.controller_type),
        tb_s=plan.tb_s,
        differentiator=flown.differentiator.type,
        t_since_t0_s=_f(s.t_s) - _f(mission.t0_controller),
        xi=_f(s.xi),
        alpha_z=_f(alpha[Z]), alpha_yaw=_f(alpha[YAW]),
        s_r_z=_f(s_r[Z]), s_r_yaw=_f(s_r[YAW]),
        tau_z_n=_f(s.tau_eta[Z]), tau_roll_nm=_f(s.tau_eta[ROLL]), tau_yaw_nm=_f(s.tau_eta[YAW]),
        coefficients=tuple(_f(c) for c in s.coefficients),
        live=True,
    )


def _median(values: Iterable[float]) -> float:
    vals = sorted(v for v in values if math.isfinite(v))
    if not vals:
        return NAN
    n = len(vals)
    return vals[n // 2] if n % 2 else 0.5 * (vals[n // 2 - 1] + vals[n // 2])


def loop_view(mission: Mission | None, profile: Profile, rate_hz: float, last_n: int = 250) -> LoopView:
    """Loop rate achieved (Hz), median latency over the last ``last_n`` steps (ms), misses."""
    if mission is None:
        return LoopView(target_hz=profile.loop.rate_hz)
    st = mission.stats
    return LoopView(
        rate_hz=rate_hz,
        target_hz=mission.plan.rate_hz,
        latency_p50_ms=_median(st.latency_ms[-last_n:]),
        deadline_misses=st.deadline_misses,
        steps=st.steps,
        saturated=bool(mission.snapshot.saturated),
    )


def safety_view(session: Session, mission: Mission | None, heartbeat_timeout_s: float,
                abort_reason: str | None) -> SafetyView:
    """Red when the supervisor is not "ok" or latched, the heartbeat is lost, or we aborted."""
    if mission is not None:
        latched = mission.supervisor.latched_reason
        state = mission.snapshot.safety
        if latched:
            return SafetyView(True, f"SAFETY LATCHED: {latched} — thrusters neutral")
        if state != "ok" and mission.phase in ("running", "stopping"):
            return SafetyView(True, f"SAFETY: {state}")
    if abort_reason:
        return SafetyView(True, f"ABORTED: {abort_reason} — neutral, released, disarm sent")
    if session.connected and session.vehicle.heartbeat_age() > heartbeat_timeout_s:
        return SafetyView(True, f"NO HEARTBEAT for {session.vehicle.heartbeat_age():.1f} s")
    return SafetyView(False, "SAFETY ok")
