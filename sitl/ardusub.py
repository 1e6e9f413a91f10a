"""``ArduSubVehicle``: the simulated BlueROV2 as a stock ArduSub 4.x autopilot over MAVLink 2.

It takes raw MAVLink bytes from one or more ground stations (one *link* each), drives the
physics (:class:`sitl.model.BlueROV2Sim`) with ArduSub's pilot-input path and motor mixing,
and queues the telemetry ArduSub would send. The behaviour follows the measurements in the
project's ArduSub notes (ArduSub 4.7 SITL, read against ArduSub's joystick.cpp,
GCS_Mavlink.cpp, failsafe.cpp and AP_Motors6DOF.cpp).

Timing
------
Everything runs in simulated time. ``advance(dt)`` runs the vehicle loop in fixed ticks of
``1 / LOOP_RATE_HZ`` (100 Hz; a fraction of a tick is carried to the next call). Each tick:
RC overrides expire, failsafes are checked, the flight mode computes the motor demands,
the physics steps one tick, then the telemetry streams due at the new time are queued.
Replies to commands, parameter requests and messages (COMMAND_ACK, PARAM_VALUE,
requested messages, STATUSTEXT about them) are queued **immediately in** ``receive``;
commands take effect at once (arming, mode) and their effect shows from the next tick.

What is simulated
-----------------
Modes MANUAL (sticks straight to the mixer, ArduPilot's norm_input: no dead zone),
STABILIZE (yaw stick through RC4_DZ = 40 us -> yaw rate, heading held after release,
roll levelled; throttle/forward/lateral passed through), ACRO (yaw rate, no hold),
ALT_HOLD (as STABILIZE, throttle stick -> climb rate with THR_DZ, depth held; takes
SET_POSITION_TARGET_GLOBAL_INT z and SET_ATTITUDE_TARGET for 5 s), SURFACE (climbs at
PILOT_SPEED_UP, idles at the surface). AUTO, GUIDED, CIRCLE, POSHOLD need a position
estimate, MOTOR_DETECT and SURFTRAK hardware the simulated vehicle does not model:
setting them answers FAILED, as a real vehicle without a positioning system does.
Unknown mode numbers answer FAILED too.

Depth is ArduSub's: (Bar30 pressure - ground pressure) / (9800 * BARO_SPEC_GRAV), with
the ground pressure taken as the sim's surface pressure (a boot-time calibration done at
the surface). The vertical speed the depth hold uses is the truth (standing in for the
EKF). The pilot gain starts at JS_GAIN_DEFAULT and moves with the default gain buttons
(11 up, 12 down).

MAVLink 2 signing (:mod:`sitl.signing`): SETUP_SIGNING, taken only while disarmed (ignored
and counted in ``stats["signing_setup_refused"]`` while armed), turns signing on for every
link as ArduPilot does; then each link signs what it sends and drops every frame not signed
with the key (counted in ``signing_rejected_unsigned`` / ``signing_rejected_bad``), except
RADIO_STATUS/RADIO and except on the links listed in ``unsigned_ok_links`` (ArduPilot's
"first serial port accepts unsigned"; none by default). An all-zero key with a zero
timestamp turns it off. The key is not kept across a reboot (a real vehicle stores it).

Not yet: missions, joystick button functions other than the defaults for mode,
arm/disarm and gain.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from gcs.link.codec import Codec, mavlink

from gcs.link.signing import is_disable_key

from sitl.ardusub_control import (DepthController, YawController, clamp, level_roll,
                                  throttle_to_climb_rate, wrap_pi)
from sitl.streams import STREAMED_MESSAGES, LinkStreams
from sitl.signing import LinkSigning, VehicleKey
from sitl.thrusters import ardusub_mix, outputs_to_pwm
from sitl.vehicle_params import STREAM_GROUPS, ParamStore

__all__ = ["ArduSubVehicle", "Mode", "MODE_NAMES", "SIMULATED_MODES", "FORCE_ARM_MAGIC"]


class Mode:
    """ArduSub custom_mode numbers."""

    STABILIZE = 0
    ACRO = 1
    ALT_HOLD = 2
    AUTO = 3
    GUIDED = 4
    CIRCLE = 7
    SURFACE = 9
    POSHOLD = 16
    MANUAL = 19
    MOTOR_DETECT = 20
    SURFTRAK = 21


MODE_NAMES: dict[int, str] = {v: k for k, v in vars(Mode).items() if not k.startswith("_")}
SIMULATED_MODES = frozenset({Mode.STABILIZE, Mode.ACRO, Mode.ALT_HOLD, Mode.SURFACE, Mode.MANUAL})
_GUIDED_FLAG_MODES = frozenset({Mode.AUTO, Mode.GUIDED, Mode.CIRCLE, Mode.POSHOLD})

#: param2 of MAV_CMD_COMPONENT_ARM_DISARM that skips the arming checks.
FORCE_ARM_MAGIC = 21196

# base_mode flags: custom mode + stabilize + manual input = 81, + armed 128 = 209, + guided 8.
_BASE_DISARMED = (mavlink.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED | mavlink.MAV_MODE_FLAG_STABILIZE_ENABLED
                  | mavlink.MAV_MODE_FLAG_MANUAL_INPUT_ENABLED)

_UINT16_MAX = 65535
_RC_RELEASE_HIGH = 65534  # releases ch9-18 in RC_CHANNELS_OVERRIDE
_N_RC = 18
_PWM_NEUTRAL = 1500
_PWM_MIN, _PWM_MAX = 1100, 1900
_LEAN_MAX_RAD = math.radians(45.0)  # STABILIZE roll/pitch target at full stick
_ATTITUDE_TARGET_TIMEOUT_S = 5.0  # SET_ATTITUDE_TARGET is honoured this long after each message
_ARDUSUB_RHO_G = 9800.0  # ArduSub's depth: (p - p_ground) / (9800 * BARO_SPEC_GRAV) (Pa/m)
_SURFACE_HOLD_MARGIN_M = 0.05  # ALT_HOLD target kept 5 cm below SURFACE_DEPTH (mode_althold.cpp)

# A simple 4S Li-ion pack (Blue Robotics 18 Ah, 14.8 V nominal): open-circuit voltage
# falling linearly with the energy drawn, a small sag under load, a small hotel load.
_BATTERY_CAPACITY_J = 18.0 * 14.8 * 3600.0
_BATTERY_V_FULL = 14.8
_BATTERY_V_EMPTY = 12.8
_BATTERY_R_OHM = 0.02
_HOTEL_LOAD_W = 10.0

_WATER_TEMPERATURE_C = 15.0
#: Simulator home (the ArduPilot SITL default site), at sea level: altitude = -depth.
_HOME_LAT_DEG = -35.363261
_HOME_LON_DEG = 149.165230
_EARTH_RADIUS_M = 6378137.0

_FLIGHT_SW_VERSION = (4 << 24) | (7 << 16) | (0 << 8) | mavlink.FIRMWARE_VERSION_TYPE_DEV
_CAPABILITIES = (mavlink.MAV_PROTOCOL_CAPABILITY_MAVLINK2 | mavlink.MAV_PROTOCOL_CAPABILITY_PARAM_FLOAT
                 | mavlink.MAV_PROTOCOL_CAPABILITY_COMMAND_INT
                 | mavlink.MAV_PROTOCOL_CAPABILITY_SET_ATTITUDE_TARGET
                 | mavlink.MAV_PROTOCOL_CAPABILITY_SET_POSITION_TARGET_GLOBAL_INT)

_SENSORS = (mavlink.MAV_SYS_STATUS_SENSOR_3D_GYRO | mavlink.MAV_SYS_STATUS_SENSOR_3D_ACCEL
            | mavlink.MAV_SYS_STATUS_SENSOR_3D_MAG | mavlink.MAV_SYS_STATUS_SENSOR_ABSOLUTE_PRESSURE
            | mavlink.MAV_SYS_STATUS_SENSOR_MOTOR_OUTPUTS | mavlink.MAV_SYS_STATUS_AHRS
            | mavlink.MAV_SYS_STATUS_SENSOR_BATTERY | mavlink.MAV_SYS_STATUS_PREARM_CHECK)

_OUTGOING_LIMIT_BYTES = 4 << 20  # a link nobody drains is dropped, not grown without bound


@dataclass
class Link:
    """One ground-station link: its own codec (sequence numbers, partial frames) and streams.

    Attributes
    ----------
    signing : sitl.signing.LinkSigning or None
        Set while the vehicle signs: ``receive`` asks ``signing.accept(msg)`` for every
        frame, and the link's codec signs outgoing frames. None: unsigned.
    """

    codec: Codec
    streams: LinkStreams
    out: bytearray = field(default_factory=bytearray)
    signing: LinkSigning | None = None
    active: bool = True


class ArduSubVehicle:
    """A simulated BlueROV2 running ArduSub 4.x, spoken to in MAVLink 2 bytes.

    Parameters
    ----------
    sim : BlueROV2Sim or None
        The physics; a default ``BlueROV2Sim(seed=seed)`` when None.
    sysid, compid : int
        The vehicle's identity (SYSID_THISMAV defaults to ``sysid``).
    params : dict of str to float, optional
        ArduSub parameter overrides at boot (e.g. ``{"FS_PILOT_INPUT": 1}``); unknown names
        raise ``ValueError``.
    boot_refusal_s : float
        For this long after boot, arming fails with "PreArm: Battery 1 unhealthy" (s).
    ekf_origin_s : float
        Time after boot when the EKF origin is set (s); before it, the altitudes in VFR_HUD,
        GLOBAL_POSITION_INT.alt and AHRS2 read 0 and lat/lon read 0.
    seed : int
        Seed of the default sim (ignored when ``sim`` is given).
    unsigned_ok_links : tuple of int
        Links that accept unsigned (and wrongly signed) input even while signing is on:
        ArduPilot's first serial port, a USB cable assumed trusted. Default none: every link
        of the in-process simulator is treated as a network link.

    Attributes
    ----------
    time_s : float
        Simulated time since boot (s), a whole number of ticks.
    armed : bool
    mode : int
        ArduSub custom_mode.
    stats : dict of str to int
        ``rx`` valid frames, ``bad_bytes`` garbage, ``ignored_foreign`` control messages
        from a sender that is not the GCS sysid (or not aimed at us), ``not_for_us``
        other messages aimed at another system, ``unhandled`` messages we do not act on,
        ``tx`` frames queued, ``tx_dropped_bytes`` dropped from undrained links;
        signing: ``signing_rejected_unsigned`` and ``signing_rejected_bad`` frames dropped
        on a signed link, ``signing_setup_refused`` SETUP_SIGNING ignored while armed.
    """

    LOOP_RATE_HZ = 100.0

    def __init__(self, sim=None, *, sysid: int = 1, compid: int = 1,
                 params: dict[str, float] | None = None, boot_refusal_s: float = 1.5,
                 ekf_origin_s: float = 15.0, seed: int = 0,
                 unsigned_ok_links: tuple[int, ...] = ()) -> None:
        if sim is None:
            from sitl.model import BlueROV2Sim

            sim = BlueROV2Sim(seed=seed)
        self.sim = sim
        self.compid = int(compid)
        self.params = ParamStore({"SYSID_THISMAV": sysid, **(params or {})})
        self.boot_refusal_s = float(boot_refusal_s)
        self.ekf_origin_s = float(ekf_origin_s)
        self._tick_s = 1.0 / self.LOOP_RATE_HZ
        self._ticks = 0
        self._carry_s = 0.0
        self._boot_sim_s = sim.time_s
        self.armed = False
        self.mode = Mode.MANUAL
        self.stats: dict[str, int] = {"rx": 0, "bad_bytes": 0, "ignored_foreign": 0,
                                      "not_for_us": 0, "unhandled": 0, "tx": 0,
                                      "tx_dropped_bytes": 0, "signing_rejected_unsigned": 0,
                                      "signing_rejected_bad": 0, "signing_setup_refused": 0}
        self.unsigned_ok_links = tuple(int(n) for n in unsigned_ok_links)
        self._signing_key: VehicleKey | None = None  # vehicle-wide, as ArduPilot stores one
        self._links: list[Link] = []
        # RC inputs: override value (0 = none) and time it was set, channels 1..18 at 0..17
        self._rc_override = [0] * _N_RC
        self._rc_override_t = [0.0] * _N_RC
        self._last_pilot_input_s: float | None = None
        self._last_gcs_s: float | None = None
        self._arm_time_s = 0.0
        self._fs_pilot = False
        self._fs_gcs = False
        self._buttons_prev = 0
        self.pilot_gain = self._boot_gain()
        self._yaw = YawController()
        self._depth = DepthController()
        self._attitude_target: tuple[float, float, float, float] | None = None  # (t, r, p, y)
        self._demand = (0.0,) * 6  # roll, pitch, yaw, throttle, forward, lateral
        self._pwm = [_PWM_NEUTRAL] * 6
        self._energy_j = 0.0
        self._battery_v = _BATTERY_V_FULL
        self._battery_a = 0.0
        # ArduSub calibrates the ground pressure at boot; the simulator calibrates as if
        # that happened at the surface before the vehicle was put at its initial depth.
        env = getattr(sim, "env_params", None)
        surface_pa = getattr(env, "surface_pressure_pa", None)
        if surface_pa is None:
            surface_pa = sim.sensors.pressure_pa.value - _ARDUSUB_RHO_G * max(sim.depth_m, 0.0)
        self._ground_pa = float(surface_pa)
        # ArduPilot saves the boot calibration as BARO<n>_GND_PRESS; a GCS reads it to turn
        # SCALED_PRESSURE<n> into depth the way the vehicle does.
        self.params.set("BARO1_GND_PRESS", self._ground_pa)
        self.params.set("BARO2_GND_PRESS", self._ground_pa)
        self.add_link()

    # --- public contract -------------------------------------------------------------------

    @property
    def time_s(self) -> float:
        """Simulated time since boot (s)."""
        return self._ticks * self._tick_s

    @property
    def sysid(self) -> int:
        """SYSID_THISMAV."""
        return int(self.params.get("SYSID_THISMAV"))

    @property
    def gcs_sysid(self) -> int:
        """MAV_GCS_SYSID (alias SYSID_MYGCS): the only sender whose pilot input is obeyed."""
        return int(self.params.get("MAV_GCS_SYSID"))

    def param(self, name: str) -> float:
        """Value of ArduSub parameter ``name`` (any alias); ``KeyError`` if unknown."""
        return self.params.get(name)

    def add_link(self) -> int:
        """Open a new link (own stream rates, sequence numbers and parser); its number.

        A link closed with :meth:`close_link` is reused (fresh parser and message
        intervals; its stream-rate parameters, if any, kept like a serial port's).
        """
        for n, lk in enumerate(self._links):
            if not lk.active:
                break
        else:
            n = len(self._links)
            self._links.append(None)  # type: ignore[arg-type]
        codec = Codec(self.sysid, self.compid)
        self._links[n] = Link(codec=codec, streams=LinkStreams(n, self.params))
        if self._signing_key is not None:  # the key is the vehicle's: new links sign too
            self._links[n].signing = self._link_signing(n, codec)
        return n

    @property
    def signing_enabled(self) -> bool:
        """True while a signing key is installed (SETUP_SIGNING)."""
        return self._signing_key is not None

    def _link_signing(self, n: int, codec: Codec) -> LinkSigning:
        return LinkSigning(self._signing_key, codec, n, n in self.unsigned_ok_links, self.stats)

    def close_link(self, link: int) -> None:
        """Stop streaming to ``link`` and drop what is queued (a client went away)."""
        lk = self._links[link]
        lk.active = False
        lk.out.clear()

    @property
    def links(self) -> list[int]:
        """Numbers of the open links."""
        return [i for i, lk in enumerate(self._links) if lk.active]

    def read_outgoing(self, link: int = 0) -> bytes:
        """Drain and return the bytes queued for ``link``."""
        lk = self._links[link]
        data = bytes(lk.out)
        lk.out.clear()
        return data

    def receive(self, data: bytes, link: int = 0) -> None:
        """Feed raw bytes from a ground station on ``link``; garbage is counted, never raised."""
        lk = self._links[link]
        before = lk.codec.bad_bytes
        msgs = lk.codec.decode(bytes(data))
        self.stats["bad_bytes"] += lk.codec.bad_bytes - before
        for msg in msgs:
            if lk.signing is not None and not lk.signing.accept(msg):  # counted by accept
                continue
            self.stats["rx"] += 1
            try:
                self._handle(msg, link)
            except Exception:  # a malformed-but-valid-CRC message must not kill the vehicle
                self.stats["unhandled"] += 1

    def advance(self, dt: float) -> None:
        """Run the vehicle for ``dt`` seconds of simulated time (whole ticks; rest carried)."""
        if not dt >= 0.0:
            raise ValueError(f"dt: expected a non-negative time step (s), got {dt!r}")
        self._carry_s += dt
        n = int(math.floor(self._carry_s / self._tick_s + 1e-6))
        if n <= 0:
            return
        self._carry_s = max(0.0, self._carry_s - n * self._tick_s)
        for _ in range(n):
            self._tick()

    # --- the loop --------------------------------------------------------------------------

    def _tick(self) -> None:
        t_prev = self.time_s
        dt = self._tick_s
        self._expire_overrides(t_prev)
        self._check_failsafes(t_prev)
        self._run_mode(t_prev, dt)
        self.sim.step(dt)
        self._ticks += 1
        self._update_battery(dt)
        t = self.time_s
        for i, lk in enumerate(self._links):
            if not lk.active:
                continue
            due = lk.streams.due(t)
            if due:
                for mid in due:
                    msg = self._build(mid)
                    if msg is not None:
                        self._send(i, msg)

    def _update_battery(self, dt: float) -> None:
        power = float(np.sum(self.sim.power_w)) + _HOTEL_LOAD_W
        self._energy_j += power * dt
        frac = min(1.0, self._energy_j / _BATTERY_CAPACITY_J)
        v_oc = _BATTERY_V_FULL - (_BATTERY_V_FULL - _BATTERY_V_EMPTY) * frac
        self._battery_a = power / v_oc
        self._battery_v = v_oc - _BATTERY_R_OHM * self._battery_a

    # --- RC channels -----------------------------------------------------------------------

    def _expire_overrides(self, t: float) -> None:
        timeout = self.params.get("RC_OVERRIDE_TIME")
        if timeout < 0:
            return  # negative: overrides never time out
        for i in range(_N_RC):
            if self._rc_override[i] and t - self._rc_override_t[i] >= timeout:
                self._rc_override[i] = 0

    def channel(self, ch: int) -> int:
        """RC channel ``ch`` (1-based) in us: the override, else 1500 (no RC receiver)."""
        v = self._rc_override[ch - 1]
        return v if v else _PWM_NEUTRAL

    def _norm(self, ch: int) -> float:
        """Channel as a demand in [-1, 1]: (pwm - 1500) / 400 (ArduPilot's norm_input, no dead zone)."""
        return (clamp(self.channel(ch), _PWM_MIN, _PWM_MAX) - _PWM_NEUTRAL) / 400.0

    def _norm_dz(self, ch: int) -> float:
        """Channel through its RCn_DZ dead zone, rescaled to reach +-1 at 1100/1900 us.

        ArduPilot's get_control_in (pwm_to_angle_dz): what the stabilised modes turn into
        yaw-rate and lean-angle targets.
        """
        pwm = clamp(self.channel(ch), _PWM_MIN, _PWM_MAX)
        dz = clamp(self.params.get(f"RC{ch}_DZ"), 0.0, 399.0)
        if pwm > _PWM_NEUTRAL + dz:
            return (pwm - _PWM_NEUTRAL - dz) / (400.0 - dz)
        if pwm < _PWM_NEUTRAL - dz:
            return (pwm - _PWM_NEUTRAL + dz) / (400.0 - dz)
        return 0.0

    def _set_override(self, ch: int, value: int, t: float) -> None:
        self._rc_override[ch - 1] = int(value)
        self._rc_override_t[ch - 1] = t

    # --- pilot gain (joystick.cpp) -----------------------------------------------------------

    def _boot_gain(self) -> float:
        p = self.params
        gmin, gmax = p.get("JS_GAIN_MIN"), p.get("JS_GAIN_MAX")
        steps = p.get("JS_GAIN_STEPS")
        gdef = p.get("JS_GAIN_DEFAULT")
        if steps <= 1 or (gmin - 0.01 < gdef < gmax + 0.01):
            gain = clamp(gdef, gmin, gmax)
        else:  # the setting nearest the middle, as ArduSub's init_joystick
            gain = gmin + (steps // 2 - 1) * (gmax - gmin) / (steps - 1)
        return clamp(gain, 0.1, 1.0)

    def _step_gain(self, direction: int) -> None:
        p = self.params
        gmin = clamp(p.get("JS_GAIN_MIN"), 0.1, 0.8)
        gmax = clamp(p.get("JS_GAIN_MAX"), gmin, 1.0)
        steps = int(clamp(p.get("JS_GAIN_STEPS"), 1, 10))
        if steps == 1:
            self.pilot_gain = clamp(p.get("JS_GAIN_DEFAULT"), gmin, gmax)
        else:
            self.pilot_gain = clamp(self.pilot_gain + direction * (gmax - gmin) / (steps - 1), gmin, gmax)
        self._statustext(mavlink.MAV_SEVERITY_INFO, f"#Gain: {self.pilot_gain * 100:2.0f}%")

    def _handle_buttons(self, buttons: int) -> None:
        """ArduSub's default button functions (no shift): 1 MANUAL, 2 ALT_HOLD, 3 STABILIZE,
        4 disarm, 6 arm, 11 gain up, 12 gain down; acted on when pressed, not while held."""
        pressed = buttons & ~self._buttons_prev
        shift = bool(buttons & (1 << 5))
        self._buttons_prev = buttons
        if not pressed or shift:
            return
        actions = {1: lambda: self._set_mode(Mode.MANUAL), 2: lambda: self._set_mode(Mode.ALT_HOLD),
                   3: lambda: self._set_mode(Mode.STABILIZE), 4: self._disarm,
                   6: lambda: self._arm(force=False), 11: lambda: self._step_gain(+1),
                   12: lambda: self._step_gain(-1)}
        for bit, action in actions.items():
            if pressed & (1 << bit):
                action()

    # --- failsafes (failsafe.cpp) ----------------------------------------------------------

    def _check_failsafes(self, t: float) -> None:
        p = self.params
        fs_pilot = int(p.get("FS_PILOT_INPUT"))
        if fs_pilot == 0:
            self._fs_pilot = False
        elif self.armed and not self._fs_pilot:
            last = max(self._last_pilot_input_s or 0.0, self._arm_time_s)
            if t - last >= p.get("FS_PILOT_TIMEOUT") - 1e-9:
                self._fs_pilot = True
                self._statustext(mavlink.MAV_SEVERITY_CRITICAL, "Lost manual control")
                for ch in range(1, 7):  # set_neutral_controls
                    self._set_override(ch, _PWM_NEUTRAL, t)
                if fs_pilot == 2:
                    self._disarm()
        fs_gcs = int(p.get("FS_GCS_ENABLE"))
        if fs_gcs == 0 or self._last_gcs_s is None:
            self._fs_gcs = False
        elif self.armed and not self._fs_gcs and t - self._last_gcs_s >= p.get("FS_GCS_TIMEOUT") - 1e-9:
            self._fs_gcs = True
            self._statustext(mavlink.MAV_SEVERITY_CRITICAL, f"MYGCS: {self.gcs_sysid}, heartbeat lost")
            if fs_gcs == 2:
                self._disarm()
            elif fs_gcs == 3:
                self._set_mode(Mode.ALT_HOLD)
            elif fs_gcs == 4:
                self._set_mode(Mode.SURFACE)

    @property
    def failsafe_active(self) -> bool:
        """Any failsafe triggered and not yet cleared (HEARTBEAT system_status 5)."""
        return self._fs_pilot or self._fs_gcs

    # --- estimates the autopilot uses --------------------------------------------------------

    def depth_estimate_m(self) -> float:
        """ArduSub's depth (m): (pressure - ground) / (9800 * BARO_SPEC_GRAV)."""
        s = self.sim.sensors.pressure_pa
        return (s.value - self._ground_pa) / (_ARDUSUB_RHO_G * self.params.get("BARO_SPEC_GRAV"))

    def _down_speed_m_s(self) -> float:
        """Vertical speed (m/s, +down): the EKF's estimate, taken from the truth here."""
        _x, _y, _z, phi, theta, _psi = self.sim.eta.tolist()
        u, v, w = self.sim.nu.tolist()[:3]
        cphi, sphi, cth, sth = math.cos(phi), math.sin(phi), math.cos(theta), math.sin(theta)
        return -sth * u + cth * sphi * v + cth * cphi * w

    # --- flight modes ----------------------------------------------------------------------

    def _run_mode(self, t: float, dt: float) -> None:
        if not self.armed:
            self._demand = (0.0,) * 6
            pwm = [_PWM_NEUTRAL] * 6
        else:
            self._demand = self._mode_demand(t, dt)
            pwm = [int(round(x)) for x in outputs_to_pwm(ardusub_mix(*self._demand))]
        if pwm != self._pwm:
            self._pwm = pwm
            self.sim.set_pwm(pwm)

    def _mode_demand(self, t: float, dt: float) -> tuple[float, ...]:
        pitch_in, roll_in, thr_in = self._norm(1), self._norm(2), self._norm(3)
        yaw_in, fwd_in, lat_in = self._norm(4), self._norm(5), self._norm(6)
        mode = self.mode
        if mode == Mode.MANUAL:  # passthrough: norm_input, no dead zone (mode_manual.cpp)
            return (roll_in, pitch_in, yaw_in, thr_in, fwd_in, lat_in)
        att = self.sim.sensors.attitude.value
        gyro = self.sim.sensors.gyro.value
        roll, yaw = att[0], att[2]
        p_rate, r_rate = gyro[0], gyro[2]
        # the stabilised modes read the sticks through their dead zones (get_control_in)
        yaw_rate_cmd = self._norm_dz(4) * math.radians(45.0 * self.params.get("ACRO_YAW_P"))
        target_roll = self._norm_dz(2) * _LEAN_MAX_RAD
        target_att = self._attitude_target
        if target_att is not None and t - target_att[0] >= _ATTITUDE_TARGET_TIMEOUT_S:
            target_att = self._attitude_target = None
        if mode == Mode.ACRO:
            yaw_out = self._yaw.update(yaw, r_rate, yaw_rate_cmd, hold=False)
            return (roll_in, pitch_in, yaw_out, thr_in, fwd_in, lat_in)
        if mode == Mode.ALT_HOLD and target_att is not None and not yaw_rate_cmd:
            target_roll = target_att[1]
            self._yaw.target_yaw_rad = target_att[3]
        yaw_out = self._yaw.update(yaw, r_rate, yaw_rate_cmd)
        roll_out = level_roll(target_roll, roll, p_rate)
        if mode == Mode.STABILIZE:
            return (roll_out, pitch_in, yaw_out, thr_in, fwd_in, lat_in)
        depth = self.depth_estimate_m()
        surface_depth_m = -self.params.get("SURFACE_DEPTH") / 100.0
        speed_up = self.params.get("PILOT_SPEED_UP") / 100.0
        if mode == Mode.SURFACE:
            if depth <= surface_depth_m:
                thr_out = 0.0  # at the surface: let the buoyancy hold it there
            else:
                thr_out = self._depth.update(depth, self._down_speed_m_s(), speed_up, dt)
            return (roll_out, pitch_in, yaw_out, thr_out, fwd_in, lat_in)
        # ALT_HOLD
        speed_dn = self.params.get("PILOT_SPEED_DN") / 100.0 or speed_up
        climb = throttle_to_climb_rate(self.channel(3), self.params.get("THR_DZ"), speed_up, speed_dn)
        at_surface = depth <= surface_depth_m
        min_target = surface_depth_m + _SURFACE_HOLD_MARGIN_M if at_surface else None
        thr_out = self._depth.update(depth, self._down_speed_m_s(), climb, dt, min_target)
        return (roll_out, pitch_in, yaw_out, thr_out, fwd_in, lat_in)

    def _set_mode(self, mode: int) -> int:
        """Switch mode; the MAV_RESULT."""
        if mode not in MODE_NAMES or mode not in SIMULATED_MODES:
            return mavlink.MAV_RESULT_FAILED
        if mode != self.mode:
            self._enter_mode(mode)
        self.mode = mode
        return mavlink.MAV_RESULT_ACCEPTED

    def _enter_mode(self, mode: int) -> None:
        if mode == Mode.MANUAL:
            # ModeManual::init: attitude inputs become thrusts, so start from neutral sticks
            for ch in range(1, 7):
                self._set_override(ch, _PWM_NEUTRAL, self.time_s)
        self._yaw.reset(self.sim.sensors.attitude.value[2])
        self._depth.reset(self.depth_estimate_m())
        self._attitude_target = None

    # --- arming ----------------------------------------------------------------------------

    def _arm(self, force: bool) -> int:
        if self.armed:
            return mavlink.MAV_RESULT_ACCEPTED
        if not force and self.params.get("ARMING_CHECK") != 0:
            if self.time_s < self.boot_refusal_s:
                self._statustext(mavlink.MAV_SEVERITY_CRITICAL, "PreArm: Battery 1 unhealthy")
                return mavlink.MAV_RESULT_FAILED
            if abs(self.channel(3) - _PWM_NEUTRAL) > self.params.get("RC3_DZ"):
                self._statustext(mavlink.MAV_SEVERITY_CRITICAL, "Arm: Throttle (RC3) is not neutral")
                return mavlink.MAV_RESULT_FAILED
        self.armed = True
        self._arm_time_s = self.time_s
        self._fs_pilot = False
        self._enter_mode(self.mode)
        return mavlink.MAV_RESULT_ACCEPTED

    def _disarm(self) -> int:
        self.armed = False
        return mavlink.MAV_RESULT_ACCEPTED

    # --- incoming messages -------------------------------------------------------------------

    def _for_us(self, target_system: int, target_component: int | None = None) -> bool:
        if target_system not in (0, self.sysid):
            return False
        return target_component is None or target_component in (0, self.compid)

    def _handle(self, msg, link: int) -> None:
        mid = msg.get_msgId()
        handler = _HANDLERS.get(mid)
        if handler is None:
            self.stats["unhandled"] += 1
            return
        handler(self, msg, link)

    def _on_heartbeat(self, msg, link: int) -> None:
        if msg.get_srcSystem() == self.gcs_sysid:
            self._gcs_seen()

    def _on_timesync(self, msg, link: int) -> None:
        """TIMESYNC request (tc1 = 0): answer with our time in tc1 and the sender's ts1,
        as ArduPilot's GCS_MAVLINK::handle_timesync does (the GCS measures the round trip)."""
        if msg.tc1 == 0:
            self._send(link, mavlink.MAVLink_timesync_message(int(self.time_s * 1e9), msg.ts1))

    def _gcs_seen(self) -> None:
        self._last_gcs_s = self.time_s
        self._fs_gcs = False

    def _pilot_input(self) -> None:
        self._last_pilot_input_s = self.time_s
        self._fs_pilot = False
        self._gcs_seen()

    def _on_manual_control(self, msg, link: int) -> None:
        # ArduSub: only from our GCS, and only when aimed exactly at this vehicle.
        if msg.get_srcSystem() != self.gcs_sysid or msg.target != self.sysid:
            self.stats["ignored_foreign"] += 1
            return
        t = self.time_s
        self._pilot_input()
        self._handle_buttons(int(msg.buttons) & 0xFFFF)
        gain = self.pilot_gain
        rpy = 0.4 * gain
        thr = 0.8 * gain * self.params.get("JS_THR_GAIN")
        ext = int(getattr(msg, "enabled_extensions", 0) or 0)
        s = int(msg.s) if ext & 1 else 0
        tt = int(msg.t) if ext & 2 else 0

        def c(v: float) -> int:
            return int(clamp(int(v), _PWM_MIN, _PWM_MAX))

        self._set_override(1, c(_PWM_NEUTRAL + s), t)  # pitch
        self._set_override(2, c(_PWM_NEUTRAL + tt), t)  # roll
        self._set_override(3, c(_PWM_NEUTRAL + thr * (msg.z - 500)), t)  # throttle, z > 500 up
        self._set_override(4, c(_PWM_NEUTRAL + rpy * msg.r), t)  # yaw
        self._set_override(5, c(_PWM_NEUTRAL + rpy * msg.x), t)  # forward
        self._set_override(6, c(_PWM_NEUTRAL + rpy * msg.y), t)  # lateral
        self._set_override(7, _PWM_NEUTRAL, t)  # camera pan (no button held)
        self._set_override(8, _PWM_NEUTRAL, t)  # camera tilt

    def _on_rc_override(self, msg, link: int) -> None:
        if msg.get_srcSystem() != self.gcs_sysid or not self._for_us(msg.target_system):
            self.stats["ignored_foreign"] += 1
            return
        t = self.time_s
        self._pilot_input()
        for ch in range(1, _N_RC + 1):
            v = int(getattr(msg, f"chan{ch}_raw"))
            if ch <= 8:
                if v == 0:
                    self._rc_override[ch - 1] = 0  # release
                    continue
                if v == _UINT16_MAX:
                    continue  # unchanged
            else:
                if v in (0, _UINT16_MAX):
                    continue
                if v == _RC_RELEASE_HIGH:
                    self._rc_override[ch - 1] = 0
                    continue
            self._set_override(ch, v, t)

    def _on_command_long(self, msg, link: int) -> None:
        if not self._for_us(msg.target_system, msg.target_component):
            self.stats["not_for_us"] += 1
            return
        params = (msg.param1, msg.param2, msg.param3, msg.param4, msg.param5, msg.param6, msg.param7)
        self._command(msg, link, msg.command, params)

    def _on_command_int(self, msg, link: int) -> None:
        if not self._for_us(msg.target_system, msg.target_component):
            self.stats["not_for_us"] += 1
            return
        params = (msg.param1, msg.param2, msg.param3, msg.param4, float(msg.x), float(msg.y), msg.z)
        self._command(msg, link, msg.command, params)

    def _command(self, msg, link: int, command: int, p: tuple[float, ...]) -> None:
        after: list = []  # messages that follow the ACK (REQUEST_MESSAGE)
        if command == mavlink.MAV_CMD_DO_SET_MODE:
            if not int(p[0]) & mavlink.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED:
                result = mavlink.MAV_RESULT_DENIED
            else:
                result = self._set_mode(int(p[1]))
        elif command == mavlink.MAV_CMD_COMPONENT_ARM_DISARM:
            force = int(round(p[1])) == FORCE_ARM_MAGIC
            if p[0] == 1.0:
                result = self._arm(force)
            elif p[0] == 0.0:
                result = self._disarm()
            else:
                result = mavlink.MAV_RESULT_UNSUPPORTED
        elif command == mavlink.MAV_CMD_SET_MESSAGE_INTERVAL:
            ok = self._links[link].streams.set_message_interval(int(p[0]), p[1])
            result = mavlink.MAV_RESULT_ACCEPTED if ok else mavlink.MAV_RESULT_DENIED
        elif command == mavlink.MAV_CMD_GET_MESSAGE_INTERVAL:
            iv = self._links[link].streams.interval_s(int(p[0]))
            result = mavlink.MAV_RESULT_ACCEPTED
            after.append(mavlink.MAVLink_message_interval_message(
                int(p[0]), -1 if iv is None else int(round(iv * 1e6))))
        elif command in (mavlink.MAV_CMD_REQUEST_MESSAGE, mavlink.MAV_CMD_REQUEST_AUTOPILOT_CAPABILITIES):
            mid = (int(p[0]) if command == mavlink.MAV_CMD_REQUEST_MESSAGE
                   else mavlink.MAVLINK_MSG_ID_AUTOPILOT_VERSION)
            out = self._build(mid) if mid in STREAMED_MESSAGES else None
            if out is None:
                result = mavlink.MAV_RESULT_DENIED
            else:
                result = mavlink.MAV_RESULT_ACCEPTED
                after.append(out)
        else:
            result = mavlink.MAV_RESULT_UNSUPPORTED
        self._send(link, mavlink.MAVLink_command_ack_message(
            command, result, 0, 0, msg.get_srcSystem(), msg.get_srcComponent()))
        for m in after:
            self._send(link, m)

    def _on_set_mode(self, msg, link: int) -> None:
        if not self._for_us(msg.target_system):
            self.stats["not_for_us"] += 1
            return
        if msg.base_mode & mavlink.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED:
            self._set_mode(int(msg.custom_mode))  # not acknowledged, as ArduSub

    def _on_request_data_stream(self, msg, link: int) -> None:
        if not self._for_us(msg.target_system, msg.target_component):
            self.stats["not_for_us"] += 1
            return
        rate = float(msg.req_message_rate) if msg.start_stop else 0.0
        streams = self._links[link].streams
        for group, sid, _default in STREAM_GROUPS:
            if msg.req_stream_id in (sid, mavlink.MAV_DATA_STREAM_ALL):
                streams.set_group_rate_hz(group, rate)
        streams.clear_overrides_in_group(msg.req_stream_id)

    def _on_param_request_list(self, msg, link: int) -> None:
        if not self._for_us(msg.target_system, msg.target_component):
            self.stats["not_for_us"] += 1
            return
        for name in self.params.names:
            self._send(link, self._param_value(name))

    def _on_param_request_read(self, msg, link: int) -> None:
        if not self._for_us(msg.target_system, msg.target_component):
            self.stats["not_for_us"] += 1
            return
        if msg.param_index >= 0:
            name = self.params.name_at(msg.param_index)
        else:
            name = _param_name(msg.param_id)
        if name is None or name not in self.params:
            return  # ArduSub answers nothing to an unknown parameter
        self._send(link, self._param_value(name))

    def _on_param_set(self, msg, link: int) -> None:
        if not self._for_us(msg.target_system, msg.target_component):
            self.stats["not_for_us"] += 1
            return
        name = _param_name(msg.param_id)
        if name not in self.params or not self.params.set(name, msg.param_value):
            return  # unknown or non-finite: no reply
        if name == "SYSID_THISMAV":
            for lk in self._links:
                lk.codec.mav.srcSystem = self.sysid
        # ArduPilot announces a changed parameter on every link.
        for i in range(len(self._links)):
            self._send(i, self._param_value(name))

    def _on_setup_signing(self, msg, link: int) -> None:
        if not self._for_us(msg.target_system, msg.target_component):
            self.stats["not_for_us"] += 1
            return
        if self.armed:  # ArduSub: only while disarmed, silently
            self.stats["signing_setup_refused"] += 1
            return
        key = bytes(int(b) & 0xFF for b in msg.secret_key)
        for lk in self._links:
            if lk.signing is not None:
                lk.signing.stop()
                lk.signing = None
        if is_disable_key(key, int(msg.initial_timestamp)):
            self._signing_key = None
            return
        self._signing_key = VehicleKey(key, int(msg.initial_timestamp), self.time_s)
        for i, lk in enumerate(self._links):
            lk.signing = self._link_signing(i, lk.codec)

    def _on_set_position_target_global_int(self, msg, link: int) -> None:
        if not self._for_us(msg.target_system, msg.target_component):
            self.stats["not_for_us"] += 1
            return
        # Only ALT_HOLD takes a position target, and only its z (a depth target).
        if self.mode != Mode.ALT_HOLD or msg.type_mask & mavlink.POSITION_TARGET_TYPEMASK_Z_IGNORE:
            return
        if msg.coordinate_frame not in (mavlink.MAV_FRAME_GLOBAL, mavlink.MAV_FRAME_GLOBAL_INT,
                                        mavlink.MAV_FRAME_GLOBAL_RELATIVE_ALT,
                                        mavlink.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT):
            return
        # Home is at the surface at sea level: altitude (m, + up) = -depth in both frames.
        self._depth.target_depth_m = -float(msg.alt)

    def _on_set_attitude_target(self, msg, link: int) -> None:
        if not self._for_us(msg.target_system, msg.target_component):
            self.stats["not_for_us"] += 1
            return
        if msg.type_mask & mavlink.ATTITUDE_TARGET_TYPEMASK_ATTITUDE_IGNORE:
            return
        roll, pitch, yaw = _quat_to_euler(msg.q)
        self._attitude_target = (self.time_s, roll, pitch, yaw)

    # --- outgoing --------------------------------------------------------------------------

    def _send(self, link: int, msg) -> None:
        lk = self._links[link]
        if not lk.active:
            return
        if lk.signing is not None:
            lk.signing.before_send(self.time_s)
        frame = lk.codec.encode(msg)
        if len(lk.out) + len(frame) > _OUTGOING_LIMIT_BYTES:
            self.stats["tx_dropped_bytes"] += len(lk.out)
            lk.out.clear()
        lk.out += frame
        self.stats["tx"] += 1

    def _statustext(self, severity: int, text: str) -> None:
        """STATUSTEXT to every link (ArduPilot's gcs().send_text)."""
        for i in range(len(self._links)):
            self._send(i, mavlink.MAVLink_statustext_message(severity, text.encode()[:50], 0, 0))

    def _param_value(self, name: str):
        p = self.params
        return mavlink.MAVLink_param_value_message(
            name.encode(), p.get(name), p.ptype(name), len(p), p.index(name))

    def _time_boot_ms(self) -> int:
        return int(round(self.time_s * 1000.0)) & 0xFFFFFFFF

    def _base_mode(self) -> int:
        base = _BASE_DISARMED
        if self.armed:
            base |= mavlink.MAV_MODE_FLAG_SAFETY_ARMED
        if self.mode in _GUIDED_FLAG_MODES:
            base |= mavlink.MAV_MODE_FLAG_GUIDED_ENABLED
        return base

    def _system_status(self) -> int:
        if self.failsafe_active:
            return mavlink.MAV_STATE_CRITICAL
        return mavlink.MAV_STATE_ACTIVE if self.armed else mavlink.MAV_STATE_STANDBY

    @property
    def ekf_origin_set(self) -> bool:
        """True once the EKF origin is set (``ekf_origin_s`` after boot)."""
        return self.time_s >= self.ekf_origin_s

    def _build(self, mid: int):
        """The message ``mid`` as it would be sent now, or None if we do not produce it."""
        builder = _BUILDERS.get(mid)
        return None if builder is None else builder(self)

    def _b_heartbeat(self):
        return mavlink.MAVLink_heartbeat_message(
            mavlink.MAV_TYPE_SUBMARINE, mavlink.MAV_AUTOPILOT_ARDUPILOTMEGA, self._base_mode(),
            self.mode, self._system_status(), 3)

    def _b_attitude(self):
        att = self.sim.sensors.attitude.value
        gyro = self.sim.sensors.gyro.value
        return mavlink.MAVLink_attitude_message(
            self._time_boot_ms(), att[0], att[1], wrap_pi(att[2]), gyro[0], gyro[1], gyro[2])

    def _heading_cdeg(self) -> int:
        yaw = self.sim.sensors.attitude.value[2]
        return int(math.degrees(yaw) * 100.0) % 36000

    def _altitude_m(self) -> float:
        """Altitude above home (m, negative underwater); 0 until the EKF origin is set."""
        return -self.depth_estimate_m() if self.ekf_origin_set else 0.0

    def _world_velocity(self) -> tuple[float, float, float]:
        _x, _y, _z, phi, theta, psi = self.sim.eta.tolist()
        u, v, w = self.sim.nu.tolist()[:3]
        cf, sf, ct, st, cp, sp = (math.cos(phi), math.sin(phi), math.cos(theta), math.sin(theta),
                                  math.cos(psi), math.sin(psi))
        vn = cp * ct * u + (cp * st * sf - sp * cf) * v + (cp * st * cf + sp * sf) * w
        ve = sp * ct * u + (sp * st * sf + cp * cf) * v + (sp * st * cf - cp * sf) * w
        vd = -st * u + ct * sf * v + ct * cf * w
        return vn, ve, vd

    def _lat_lon_e7(self) -> tuple[int, int]:
        if not self.ekf_origin_set:
            return 0, 0
        x, y = self.sim.eta.tolist()[:2]
        lat = _HOME_LAT_DEG + math.degrees(x / _EARTH_RADIUS_M)
        lon = _HOME_LON_DEG + math.degrees(y / (_EARTH_RADIUS_M * math.cos(math.radians(_HOME_LAT_DEG))))
        return int(round(lat * 1e7)), int(round(lon * 1e7))

    def _b_vfr_hud(self):
        vn, ve, vd = self._world_velocity()
        speed = math.hypot(vn, ve)
        throttle_pct = int(round((self._demand[3] + 1.0) * 50.0))  # motors' throttle 0..1, 0.5 neutral
        return mavlink.MAVLink_vfr_hud_message(
            speed, speed, self._heading_cdeg() // 100, throttle_pct, self._altitude_m(), -vd)

    def _b_ahrs2(self):
        att = self.sim.sensors.attitude.value
        lat, lon = self._lat_lon_e7()
        return mavlink.MAVLink_ahrs2_message(att[0], att[1], wrap_pi(att[2]), self._altitude_m(), lat, lon)

    def _b_global_position_int(self):
        vn, ve, vd = self._world_velocity()
        lat, lon = self._lat_lon_e7()
        rel_alt_mm = int(round(-self.depth_estimate_m() * 1000.0))
        alt_mm = int(round(self._altitude_m() * 1000.0))
        return mavlink.MAVLink_global_position_int_message(
            self._time_boot_ms(), lat, lon, alt_mm, rel_alt_mm, int(round(vn * 100)),
            int(round(ve * 100)), int(round(vd * 100)), self._heading_cdeg())

    #: Whether the vehicle has positioning (a DVL, or the simulator's truth standing in for
    #: one). Without it ArduSub has no LOCAL_POSITION_NED to send, as on a stock BlueROV2.
    positioning = True

    def _b_local_position_ned(self):
        if not self.positioning:
            return None
        x, y, z = self.sim.eta.tolist()[:3]
        vn, ve, vd = self._world_velocity()
        return mavlink.MAVLink_local_position_ned_message(self._time_boot_ms(), x, y, z, vn, ve, vd)

    def _b_scaled_pressure(self, cls=mavlink.MAVLink_scaled_pressure_message):
        p = self.sim.sensors.pressure_pa.value
        return cls(self._time_boot_ms(), p / 100.0, 0.0, int(_WATER_TEMPERATURE_C * 100), 0)

    def _b_scaled_pressure2(self):
        return self._b_scaled_pressure(mavlink.MAVLink_scaled_pressure2_message)

    def _b_servo_output_raw(self):
        t_us = int(round(self.time_s * 1e6)) & 0xFFFFFFFF
        return mavlink.MAVLink_servo_output_raw_message(t_us, 0, *self._pwm, 0, 0, *([0] * 8))

    def _b_rc_channels(self):
        chans = [self.channel(ch) for ch in range(1, 17)]
        return mavlink.MAVLink_rc_channels_message(
            self._time_boot_ms(), 16, *chans, _UINT16_MAX, _UINT16_MAX, 255)

    def _b_sys_status(self):
        healthy = _SENSORS
        if self.time_s < self.boot_refusal_s:
            healthy &= ~(mavlink.MAV_SYS_STATUS_SENSOR_BATTERY | mavlink.MAV_SYS_STATUS_PREARM_CHECK)
        enabled = _SENSORS if self.armed else _SENSORS & ~mavlink.MAV_SYS_STATUS_SENSOR_MOTOR_OUTPUTS
        remaining = int(round(100.0 * max(0.0, 1.0 - self._energy_j / _BATTERY_CAPACITY_J)))
        return mavlink.MAVLink_sys_status_message(
            _SENSORS, enabled, healthy, 150, int(round(self._battery_v * 1000)),
            int(round(self._battery_a * 100)), remaining, 0, 0, 0, 0, 0, 0, 0, 0, 0)

    def _b_named_value_float(self):
        return mavlink.MAVLink_named_value_float_message(self._time_boot_ms(), b"PilotGain", self.pilot_gain)

    def _b_system_time(self):
        return mavlink.MAVLink_system_time_message(0, self._time_boot_ms())

    def _b_autopilot_version(self):
        return mavlink.MAVLink_autopilot_version_message(
            _CAPABILITIES, _FLIGHT_SW_VERSION, 0, 0, 0, [0] * 8, [0] * 8, [0] * 8, 0, 0, 0, [0] * 18)


def _param_name(param_id) -> str:
    if isinstance(param_id, bytes):
        param_id = param_id.decode("ascii", "replace")
    return str(param_id).split("\x00", 1)[0]


def _quat_to_euler(q) -> tuple[float, float, float]:
    """Quaternion (w, x, y, z) to roll, pitch, yaw (rad, ZYX)."""
    w, x, y, z = (float(v) for v in q)
    roll = math.atan2(2.0 * (w * x + y * z), 1.0 - 2.0 * (x * x + y * y))
    pitch = math.asin(clamp(2.0 * (w * y - z * x), -1.0, 1.0))
    yaw = math.atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))
    return roll, pitch, yaw


_HANDLERS = {
    mavlink.MAVLINK_MSG_ID_HEARTBEAT: ArduSubVehicle._on_heartbeat,
    mavlink.MAVLINK_MSG_ID_MANUAL_CONTROL: ArduSubVehicle._on_manual_control,
    mavlink.MAVLINK_MSG_ID_RC_CHANNELS_OVERRIDE: ArduSubVehicle._on_rc_override,
    mavlink.MAVLINK_MSG_ID_COMMAND_LONG: ArduSubVehicle._on_command_long,
    mavlink.MAVLINK_MSG_ID_COMMAND_INT: ArduSubVehicle._on_command_int,
    mavlink.MAVLINK_MSG_ID_SET_MODE: ArduSubVehicle._on_set_mode,
    mavlink.MAVLINK_MSG_ID_REQUEST_DATA_STREAM: ArduSubVehicle._on_request_data_stream,
    mavlink.MAVLINK_MSG_ID_PARAM_REQUEST_LIST: ArduSubVehicle._on_param_request_list,
    mavlink.MAVLINK_MSG_ID_PARAM_REQUEST_READ: ArduSubVehicle._on_param_request_read,
    mavlink.MAVLINK_MSG_ID_PARAM_SET: ArduSubVehicle._on_param_set,
    mavlink.MAVLINK_MSG_ID_SET_POSITION_TARGET_GLOBAL_INT: ArduSubVehicle._on_set_position_target_global_int,
    mavlink.MAVLINK_MSG_ID_SET_ATTITUDE_TARGET: ArduSubVehicle._on_set_attitude_target,
    mavlink.MAVLINK_MSG_ID_SETUP_SIGNING: ArduSubVehicle._on_setup_signing,
    mavlink.MAVLINK_MSG_ID_TIMESYNC: ArduSubVehicle._on_timesync,
}

_BUILDERS = {
    mavlink.MAVLINK_MSG_ID_HEARTBEAT: ArduSubVehicle._b_heartbeat,
    mavlink.MAVLINK_MSG_ID_ATTITUDE: ArduSubVehicle._b_attitude,
    mavlink.MAVLINK_MSG_ID_AHRS2: ArduSubVehicle._b_ahrs2,
    mavlink.MAVLINK_MSG_ID_VFR_HUD: ArduSubVehicle._b_vfr_hud,
    mavlink.MAVLINK_MSG_ID_GLOBAL_POSITION_INT: ArduSubVehicle._b_global_position_int,
    mavlink.MAVLINK_MSG_ID_LOCAL_POSITION_NED: ArduSubVehicle._b_local_position_ned,
    mavlink.MAVLINK_MSG_ID_SCALED_PRESSURE: ArduSubVehicle._b_scaled_pressure,
    mavlink.MAVLINK_MSG_ID_SCALED_PRESSURE2: ArduSubVehicle._b_scaled_pressure2,
    mavlink.MAVLINK_MSG_ID_SERVO_OUTPUT_RAW: ArduSubVehicle._b_servo_output_raw,
    mavlink.MAVLINK_MSG_ID_RC_CHANNELS: ArduSubVehicle._b_rc_channels,
    mavlink.MAVLINK_MSG_ID_SYS_STATUS: ArduSubVehicle._b_sys_status,
    mavlink.MAVLINK_MSG_ID_NAMED_VALUE_FLOAT: ArduSubVehicle._b_named_value_float,
    mavlink.MAVLINK_MSG_ID_SYSTEM_TIME: ArduSubVehicle._b_system_time,
    mavlink.MAVLINK_MSG_ID_AUTOPILOT_VERSION: ArduSubVehicle._b_autopilot_version,
}
