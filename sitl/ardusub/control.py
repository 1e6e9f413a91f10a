"""The simulated ArduSub's flight-mode controllers: pure functions of state, inputs and dt.

These stand in for ArduSub's attitude and position controllers (AC_AttitudeControl_Sub,
AC_PosControl). They are deliberately simple cascades tuned on :class:`sitl.model.
BlueROV2Sim`; they reproduce what the app can observe (a yaw rate per stick, a heading
held after release, a depth held to about a centimetre, a climb rate per throttle stick),
not ArduSub's exact transients.

Conventions: NED, depth +down (m), yaw clockwise seen from above (rad); demands are the
normalised motor-mix inputs of :func:`sitl.thrusters.ardusub_mix` in [-1, 1], throttle > 0
up. No I/O, no clock: time arrives as ``dt_s``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from sitl.angles import wrap_pi

__all__ = ["wrap_pi", "clamp", "YawController", "level_roll", "DepthController",
           "throttle_to_climb_rate"]

# Gains, tuned on the default BlueROV2Sim (yaw inertia ~0.28 kg m^2 with added mass,
# heave mass ~26 kg with added mass; T200 dead band ~ +-0.07 of output).
_YAW_ANGLE_P = 4.0  # 1/s: heading error (rad) -> yaw rate target (rad/s)
_YAW_RATE_P = 0.6  # output per rad/s of yaw rate error
_YAW_RATE_FF = 0.25  # output per rad/s of target yaw rate (feed-forward)
_YAW_RATE_MAX = math.radians(90.0)  # rad/s, heading-hold rate limit
_YAW_CAPTURE_RATE = math.radians(5.0)  # rad/s: capture the heading once the turn has decayed
_ROLL_P = 1.5  # output per rad of roll error
_ROLL_D = 0.3  # output per rad/s of roll rate
_DEPTH_POS_P = 1.5  # 1/s: depth error (m) -> vertical speed target (m/s)
_DEPTH_SPEED_MAX = 0.5  # m/s, speed target limit when closing a large depth error
_DEPTH_SPEED_P = 6.0  # output per m/s of vertical speed error
_DEPTH_I = 3.0  # output per m s of depth error
_DEPTH_I_LIMIT = 0.4  # anti-windup bound on the integral term (output units)
_DEPTH_I_ZONE_M = 0.1  # integrate only this close to the target
_DEPTH_LEASH_M = 0.5  # the depth target never leads the vehicle by more than this


def clamp(x: float, lo: float, hi: float) -> float:
    """``x`` limited to [lo, hi]."""
    return lo if x < lo else hi if x > hi else x


def throttle_to_climb_rate(ch3_pwm_us: float, deadzone: float, speed_up_m_s: float,
                           speed_dn_m_s: float) -> float:
    """Pilot climb rate (m/s, + up) from the throttle channel, as ArduSub's ALT_HOLD does.

    ArduSub maps RC3 1100..1900 us to a 0..1000 control value; within
    ``500 +- deadzone`` the climb rate is zero, above it rises linearly to
    ``speed_up_m_s`` at 1000, below it to ``-speed_dn_m_s`` at 0
    (Sub::get_pilot_desired_climb_rate).

    Parameters
    ----------
    ch3_pwm_us : float
        Throttle channel (us).
    deadzone : float
        THR_DZ, in control units (0..400 of 0..1000).
    speed_up_m_s, speed_dn_m_s : float
        Climb and descent rate at full stick (m/s, both positive).
    """
    c = clamp((ch3_pwm_us - 1100.0) * 1000.0 / 800.0, 0.0, 1000.0)
    dz = clamp(deadzone, 0.0, 400.0)
    top, bottom = 500.0 + dz, 500.0 - dz
    if c > top:
        return speed_up_m_s * (c - top) / (1000.0 - top)
    if c < bottom:
        return speed_dn_m_s * (c - bottom) / bottom
    return 0.0


@dataclass
class YawController:
    """Yaw rate from the stick, heading held after release (STABILIZE / ALT_HOLD).

    Attributes
    ----------
    target_yaw_rad : float or None
        Heading being held; None while turning (captured when the turn has decayed).
    """

    target_yaw_rad: float | None = None

    def reset(self, yaw_rad: float) -> None:
        """Hold the present heading (on arming or entering a mode)."""
        self.target_yaw_rad = yaw_rad

    def update(self, yaw_rad: float, yaw_rate_rad_s: float, rate_cmd_rad_s: float | None,
               hold: bool = True) -> float:
        """Yaw demand in [-1, 1].

        Parameters
        ----------
        yaw_rad, yaw_rate_rad_s : float
            Measured heading (rad) and body yaw rate r (rad/s).
        rate_cmd_rad_s : float or None
            Pilot's yaw rate (rad/s); None or 0 when the stick is centred.
        hold : bool
            Hold the heading when the stick is centred (False in ACRO: rate only).
        """
        if rate_cmd_rad_s:
            self.target_yaw_rad = None
            target_rate = rate_cmd_rad_s
        elif not hold:
            target_rate = 0.0
        else:
            if self.target_yaw_rad is None and abs(yaw_rate_rad_s) < _YAW_CAPTURE_RATE:
                self.target_yaw_rad = yaw_rad
            if self.target_yaw_rad is None:
                target_rate = 0.0  # let the turn decay, then capture
            else:
                err = wrap_pi(self.target_yaw_rad - yaw_rad)
                target_rate = clamp(_YAW_ANGLE_P * err, -_YAW_RATE_MAX, _YAW_RATE_MAX)
        out = _YAW_RATE_FF * target_rate + _YAW_RATE_P * (target_rate - yaw_rate_rad_s)
        return clamp(out, -1.0, 1.0)


def level_roll(target_roll_rad: float, roll_rad: float, roll_rate_rad_s: float) -> float:
    """Roll demand in [-1, 1] levelling the vehicle to ``target_roll_rad`` (PD)."""
    return clamp(_ROLL_P * (target_roll_rad - roll_rad) - _ROLL_D * roll_rate_rad_s, -1.0, 1.0)


@dataclass
class DepthController:
    """Depth hold with a climb-rate input (ALT_HOLD, SURFACE): PID on depth, D on speed error.

    Attributes
    ----------
    target_depth_m : float
        Depth being held (m, +down).
    integral : float
        Integral term (output units), bounded for anti-windup.
    """

    target_depth_m: float = 0.0
    integral: float = 0.0
    _climbing: bool = False

    def reset(self, depth_m: float) -> None:
        """Hold ``depth_m`` from now, integral cleared."""
        self.target_depth_m = depth_m
        self.integral = 0.0
        self._climbing = False

    def update(self, depth_m: float, down_speed_m_s: float, climb_cmd_m_s: float, dt_s: float,
               min_target_depth_m: float | None = None) -> float:
        """Throttle demand in [-1, 1] (+ up).

        Parameters
        ----------
        depth_m : float
            Measured depth (m, +down).
        down_speed_m_s : float
            Vertical speed (m/s, +down).
        climb_cmd_m_s : float
            Pilot climb rate (m/s, + up); moves the target, limited to a leash ahead of
            the vehicle.
        dt_s : float
            Controller period (s).
        min_target_depth_m : float or None
            The target is kept at least this deep (ArduSub keeps ALT_HOLD's target below
            the surface).
        """
        if climb_cmd_m_s:
            self.target_depth_m -= climb_cmd_m_s * dt_s
            self.target_depth_m = clamp(self.target_depth_m, depth_m - _DEPTH_LEASH_M,
                                        depth_m + _DEPTH_LEASH_M)
        elif self._climbing:
            self.target_depth_m = depth_m  # stick released: hold where the vehicle is
        self._climbing = bool(climb_cmd_m_s)
        if min_target_depth_m is not None and self.target_depth_m < min_target_depth_m:
            self.target_depth_m = min_target_depth_m
        err = depth_m - self.target_depth_m  # > 0: too deep, push up
        # cascade: depth error -> vertical speed target (limited) -> throttle, plus an
        # integral on the depth error near the target (buoyancy, T200 dead band)
        speed_target_down = clamp(-_DEPTH_POS_P * err, -_DEPTH_SPEED_MAX, _DEPTH_SPEED_MAX)
        speed_target_down -= climb_cmd_m_s
        if not climb_cmd_m_s and abs(err) < _DEPTH_I_ZONE_M:
            self.integral = clamp(self.integral + _DEPTH_I * err * dt_s, -_DEPTH_I_LIMIT,
                                  _DEPTH_I_LIMIT)
        out = _DEPTH_SPEED_P * (down_speed_m_s - speed_target_down) + self.integral
        return clamp(out, -1.0, 1.0)
