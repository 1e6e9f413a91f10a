"""The vehicle's messages decoded into typed telemetry (issue 23 item 3): pure, no I/O.

:class:`Decoder` takes each message from the link with its receive time and keeps the
newest sample of each quantity (:class:`Telemetry`, with the vehicle's own timestamp), the
command ACKs, the measured arrival rates and the link's latency (TIMESYNC); a new attitude
and each STATUSTEXT are events. :class:`RebootDetector` decides from time_boot_ms that the
vehicle rebooted. :class:`gcs.vehicle.Vehicle` owns one and adds the commands.

Depth sources (ArduSub): SCALED_PRESSURE2 / SCALED_PRESSURE (press_abs in hPa; depth =
(p - p_surface) / (rho g)), GLOBAL_POSITION_INT.relative_alt (mm, negative underwater),
VFR_HUD.alt (m, negative underwater, 0 until the EKF origin is set), LOCAL_POSITION_NED.z
(+depth).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

from gcs.events import Event
from gcs.link.codec import mavlink
from gcs.link.rates import RateMeter
from gcs.samples import Attitude, Battery, EkfStatus, Heartbeat, Imu, PositionNED, Sample, SysHealth, imu_from

__all__ = ["Telemetry", "Decoder", "RebootDetector", "MODES", "MODE_NAMES", "DEPTH_SOURCES", "PA_PER_M_FRESH"]

#: ArduSub's mode numbers (custom_mode) and names.
MODES = {
    "STABILIZE": 0, "ACRO": 1, "ALT_HOLD": 2, "AUTO": 3, "GUIDED": 4, "CIRCLE": 7,
    "SURFACE": 9, "POSHOLD": 16, "MANUAL": 19, "MOTOR_DETECT": 20, "SURFTRAK": 21,
}
MODE_NAMES = {v: k for k, v in MODES.items()}

DEPTH_SOURCES = ("scaled_pressure2", "scaled_pressure", "global_position_int", "vfr_hud", "local_position_ned")

#: ArduSub converts pressure to depth with 9800 Pa/m times BARO_SPEC_GRAV (fresh water 1.0).
PA_PER_M_FRESH = 9800.0

@dataclass
class Telemetry:
    """Newest values from the vehicle. Angles in rad, depth in m (+down), rates in rad/s."""

    heartbeat: Sample[Heartbeat] | None = None
    heartbeats: int = 0
    attitude: Sample[Attitude] | None = None
    depth: dict[str, Sample[float]] = field(default_factory=dict)  #: depth (m, +down) per source name
    servo_pwm: Sample[tuple[int, ...]] | None = None  #: 6 PWMs (us)
    battery: Sample[Battery] | None = None
    pilot_gain: Sample[float] | None = None
    position_ned: Sample[PositionNED] | None = None
    imu: dict[str, Sample[Imu]] = field(default_factory=dict)  #: per message name: raw_imu, scaled_imu2
    ekf: Sample[EkfStatus] | None = None  #: EKF_STATUS_REPORT
    ekf_valid_since_rx: float | None = None  #: t_rx of the first report of the current run of valid flags
    health: Sample[SysHealth] | None = None  #: SYS_STATUS sensor bits
    statustext: list[tuple[float, int, str]] = field(default_factory=list)  #: (t_rx, severity, text)
    params: dict[str, float] = field(default_factory=dict)
    vehicle_boot_s: float | None = None  #: newest time_boot_ms seen, s

    @property
    def armed(self) -> bool:
        return bool(self.heartbeat and self.heartbeat.value.armed)

    @property
    def mode(self) -> int | None:
        return self.heartbeat.value.mode if self.heartbeat else None

    @property
    def mode_name(self) -> str:
        m = self.mode
        return "-" if m is None else MODE_NAMES.get(m, str(m))


class RebootDetector:
    """A reboot is time since boot going back by more than :attr:`JUMP_S` in
    :attr:`CONFIRM` messages in a row (one corrupt or forged frame is not one)."""

    #: time_boot_ms going back by more than this (s) means a reboot, not reordering...
    JUMP_S = 1.0
    #: ...once this many messages in a row say so
    CONFIRM = 3

    def __init__(self) -> None:
        self.reboots = 0
        self.times: list[float] = []  #: clock s of each reboot seen
        self._run: list[float] = []

    def observe(self, tm: Telemetry, tv: float, t: float) -> None:
        """A message stamped ``tv`` (vehicle s since boot) received at ``t`` (clock s)."""
        if tm.vehicle_boot_s is not None and tv + self.JUMP_S < tm.vehicle_boot_s:
            run = self._run
            if run and tv + self.JUMP_S < run[-1]:
                run.clear()  # back again within the run: noise, start over
            run.append(tv)
            if len(run) >= self.CONFIRM:
                self.reboots += 1
                self.times.append(t)
                run.clear()
                tm.vehicle_boot_s = tv
        else:
            self._run.clear()
            tm.vehicle_boot_s = tv if tm.vehicle_boot_s is None else max(tv, tm.vehicle_boot_s)


class Decoder:
    """Messages into :class:`Telemetry` (module notes).

    Parameters
    ----------
    spec_gravity : float
        Water specific gravity for pressure -> depth when the vehicle's BARO_SPEC_GRAV is not
        read (1.0 fresh water, ~1.025 sea water).
    """

    #: round-trip samples kept for the latency estimate (TIMESYNC, 1 Hz)
    RTT_WINDOW = 5

    def __init__(self, spec_gravity: float = 1.0) -> None:
        self.tm = Telemetry()
        self.spec_gravity = spec_gravity
        #: surface pressure (Pa) per pressure message, when the app sets it (a surface zero)
        self.surface_pa: dict[str, float] = {}
        self._first_pa: dict[str, float] = {}
        self._ground_pa: dict[str, float] = {}  # the last valid BARO<n>_GND_PRESS by name
        self.acks: dict[int, tuple[int, float]] = {}  #: command -> (MAV_RESULT, t_rx) of its last ACK
        self.reboot = RebootDetector()
        self.last_rx: float | None = None  #: clock s of the last message
        self._rtt: list[float] = []
        self.latency_s = 0.0  #: one-way link latency: half the median TIMESYNC round trip (s)
        #: (t_rx, severity, text) of every STATUSTEXT (the telemetry's list is trimmed)
        self.on_statustext: Event[[float, int, str]] = Event("statustext")
        #: (t_rx) of every new ATTITUDE (a sample-synchronous loop wakes on it)
        self.on_attitude: Event[[float]] = Event("attitude")
        #: measured arrival rate per message type (Hz), on the vehicle's timestamps
        self.rates = RateMeter()

    def decode(self, msg: Any, t: float) -> None:  # msg: pymavlink's (untyped) message
        """Take in one message received at ``t`` (clock s): the telemetry, the reboot check,
        the rates, the ACKs; the events for an attitude and a STATUSTEXT."""
        mtype = msg.get_type()
        self.last_rx = t
        tm = self.tm
        boot_ms = getattr(msg, "time_boot_ms", None)
        tv = boot_ms / 1000.0 if boot_ms is not None else (tm.vehicle_boot_s or 0.0)
        self.rates.observe(mtype, tv if boot_ms is not None else None, t)
        if boot_ms is not None:
            self.reboot.observe(tm, tv, t)
        if mtype == "HEARTBEAT":
            if msg.type != mavlink.MAV_TYPE_SUBMARINE:  # another station's (a GCS) or component's
                return
            armed = bool(msg.base_mode & mavlink.MAV_MODE_FLAG_SAFETY_ARMED)
            tm.heartbeat = Sample(Heartbeat(armed, msg.custom_mode, msg.system_status), tv, t)
            tm.heartbeats += 1
        elif mtype == "ATTITUDE":
            r, p, y, rs, ps, ys = msg.roll, msg.pitch, msg.yaw, msg.rollspeed, msg.pitchspeed, msg.yawspeed
            # the sum of float32 values is finite exactly when each is (NaN and inf carry through)
            if math.isfinite(r + p + y + rs + ps + ys):
                tm.attitude = Sample(Attitude(r, p, y, rs, ps, ys), tv, t)
                self.on_attitude.emit(t)
        elif mtype in ("RAW_IMU", "SCALED_IMU2"):
            # (int16 fields: always finite)
            t_imu = msg.time_usec / 1e6 if mtype == "RAW_IMU" else tv
            tm.imu[mtype.lower()] = Sample(imu_from(msg), t_imu, t)
        elif mtype == "EKF_STATUS_REPORT":
            ekf = EkfStatus(msg.flags, msg.velocity_variance, msg.pos_vert_variance, msg.compass_variance)
            if ekf.missing:
                tm.ekf_valid_since_rx = None
            elif tm.ekf_valid_since_rx is None:
                tm.ekf_valid_since_rx = t
            tm.ekf = Sample(ekf, tv, t)
        elif mtype in ("SCALED_PRESSURE", "SCALED_PRESSURE2"):
            p_pa = msg.press_abs * 100.0
            if math.isfinite(p_pa) and p_pa > 0:
                key = mtype.lower()
                p0 = self._surface_pressure(key, p_pa)
                depth = (p_pa - p0) / (PA_PER_M_FRESH * self.spec_gravity)
                if math.isfinite(depth):
                    tm.depth[key] = Sample(depth, tv, t)
        elif mtype == "GLOBAL_POSITION_INT":
            tm.depth["global_position_int"] = Sample(-msg.relative_alt / 1000.0, tv, t)
        elif mtype == "VFR_HUD":
            if math.isfinite(msg.alt):
                tm.depth["vfr_hud"] = Sample(-msg.alt, tv, t)
        elif mtype == "LOCAL_POSITION_NED":
            if all(math.isfinite(v) for v in (msg.x, msg.y, msg.z)):
                tm.depth["local_position_ned"] = Sample(msg.z, tv, t)
                tm.position_ned = Sample(PositionNED(msg.x, msg.y, msg.z), tv, t)
        elif mtype == "SERVO_OUTPUT_RAW":
            pwm = (msg.servo1_raw, msg.servo2_raw, msg.servo3_raw, msg.servo4_raw, msg.servo5_raw, msg.servo6_raw)
            tm.servo_pwm = Sample(pwm, msg.time_usec / 1e6, t)
        elif mtype == "SYS_STATUS":
            bat = Battery(msg.voltage_battery / 1000.0, msg.current_battery / 100.0, msg.battery_remaining)
            tm.battery = Sample(bat, tv, t)
            tm.health = Sample(SysHealth(msg.onboard_control_sensors_present, msg.onboard_control_sensors_enabled,
                                         msg.onboard_control_sensors_health), tv, t)
        elif mtype == "NAMED_VALUE_FLOAT":
            if msg.name.rstrip("\x00") == "PilotGain" and math.isfinite(msg.value) and msg.value > 0:
                tm.pilot_gain = Sample(float(msg.value), tv, t)
        elif mtype == "STATUSTEXT":
            text = msg.text.rstrip("\x00")
            tm.statustext.append((t, msg.severity, text))
            del tm.statustext[:-200]
            self.on_statustext.emit(t, msg.severity, text)
        elif mtype == "TIMESYNC":
            if msg.tc1 != 0 and msg.ts1 > 0:  # the vehicle's answer to our request
                rtt = t - msg.ts1 / 1e9
                if 0.0 <= rtt < 30.0:
                    self._rtt.append(rtt)
                    del self._rtt[:-self.RTT_WINDOW]
                    r = sorted(self._rtt)  # here, not per read: every control step reads it
                    self.latency_s = r[len(r) // 2] / 2.0
        elif mtype == "COMMAND_ACK":
            self.acks[msg.command] = (msg.result, t)
        elif mtype == "PARAM_VALUE":
            tm.params[msg.param_id.rstrip("\x00")] = float(msg.param_value)

    def _surface_pressure(self, key: str, sample_pa: float) -> float:
        """Surface pressure (Pa) for ``key``: set by the app, else the vehicle's BARO<n>_GND_PRESS
        (docs/sensor-models.md, "The ground pressure"), each PARAM_VALUE of it (answer or
        announcement) followed; the last one stands while ``read_param`` re-reads it. Before
        any, the first sample (right when connecting with the vehicle at the surface)."""
        if key in self.surface_pa:
            return self.surface_pa[key]
        name = "BARO2_GND_PRESS" if key == "scaled_pressure2" else "BARO1_GND_PRESS"
        v = self.tm.params.get(name)
        if v is not None and math.isfinite(v) and v > 0:
            self._ground_pa[name] = v
            return v
        if name in self._ground_pa:
            return self._ground_pa[name]
        return self._first_pa.setdefault(key, sample_pa)
