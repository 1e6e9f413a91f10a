"""Pilot input: RC channels from MANUAL_CONTROL and RC_CHANNELS_OVERRIDE, the pilot gain, buttons.

ArduSub has no RC receiver on a BlueROV2: every channel is a GCS override (0 = none, so
the channel reads 1500 us), which expires RC_OVERRIDE_TIME seconds after it was set.
MANUAL_CONTROL is turned into overrides of channels 1-8 as joystick.cpp does; the pilot
gain starts at JS_GAIN_DEFAULT and moves with the default gain buttons.
"""

from __future__ import annotations

from typing import Any

from sitl.ardusub.control import clamp
from sitl.vehicle_params import ParamStore

__all__ = ["N_RC", "PWM_NEUTRAL", "PWM_MIN", "PWM_MAX", "UINT16_MAX", "RcInput", "PilotGain", "Buttons"]

N_RC = 18  #: RC channels 1..18
PWM_NEUTRAL = 1500  #: us
PWM_MIN, PWM_MAX = 1100, 1900  #: us, the stick range
UINT16_MAX = 65535  #: "unchanged" in RC_CHANNELS_OVERRIDE (and UINT16_MAX in RC_CHANNELS)
_RC_RELEASE_HIGH = 65534  # releases ch9-18 in RC_CHANNELS_OVERRIDE
_SHIFT_BUTTON = 5  # ArduSub's default shift button: while held, the others do nothing


def _stick(v: float) -> int:
    return int(clamp(int(v), PWM_MIN, PWM_MAX))


class RcInput:
    """RC channels 1..18 as overrides (us) with the time each was set (s since boot).

    Parameters
    ----------
    params : ParamStore
        RC_OVERRIDE_TIME and RCn_DZ are read when used.
    """

    def __init__(self, params: ParamStore) -> None:
        self._params = params
        self._value = [0] * N_RC  # override (us), 0 = none; channel n at n - 1
        self._set_at_s = [0.0] * N_RC

    def expire(self, t_s: float) -> None:
        """Drop overrides older than RC_OVERRIDE_TIME (s; negative: never)."""
        timeout = self._params.get("RC_OVERRIDE_TIME")
        if timeout < 0:
            return
        for i in range(N_RC):
            if self._value[i] and t_s - self._set_at_s[i] >= timeout:
                self._value[i] = 0

    def channel(self, ch: int) -> int:
        """RC channel ``ch`` (1-based) in us: the override, else 1500 (no RC receiver)."""
        v = self._value[ch - 1]
        return v if v else PWM_NEUTRAL

    def norm(self, ch: int) -> float:
        """Channel as a demand in [-1, 1]: (pwm - 1500) / 400 (ArduPilot's norm_input, no dead zone)."""
        return (clamp(self.channel(ch), PWM_MIN, PWM_MAX) - PWM_NEUTRAL) / 400.0

    def norm_dz(self, ch: int) -> float:
        """Channel through its RCn_DZ dead zone, rescaled to reach +-1 at 1100/1900 us.

        ArduPilot's get_control_in (pwm_to_angle_dz): what the stabilised modes turn into
        yaw-rate and lean-angle targets.
        """
        pwm = clamp(self.channel(ch), PWM_MIN, PWM_MAX)
        dz = clamp(self._params.get(f"RC{ch}_DZ"), 0.0, 399.0)
        if pwm > PWM_NEUTRAL + dz:
            return (pwm - PWM_NEUTRAL - dz) / (400.0 - dz)
        if pwm < PWM_NEUTRAL - dz:
            return (pwm - PWM_NEUTRAL + dz) / (400.0 - dz)
        return 0.0

    def set(self, ch: int, value_us: int, t_s: float) -> None:
        """Override channel ``ch`` with ``value_us`` from ``t_s``."""
        self._value[ch - 1] = int(value_us)
        self._set_at_s[ch - 1] = t_s

    def release(self, ch: int) -> None:
        """Drop the override of channel ``ch``."""
        self._value[ch - 1] = 0

    def neutral_sticks(self, t_s: float) -> None:
        """Channels 1-6 to 1500 us (ArduSub's set_neutral_controls)."""
        for ch in range(1, 7):
            self.set(ch, PWM_NEUTRAL, t_s)

    def apply_manual_control(self, msg: Any, gain: float, t_s: float) -> None:
        """MANUAL_CONTROL to channels 1-8 (joystick.cpp), scaled by the pilot ``gain``."""
        rpy = 0.4 * gain
        thr = 0.8 * gain * self._params.get("JS_THR_GAIN")
        ext = int(getattr(msg, "enabled_extensions", 0) or 0)
        s = int(msg.s) if ext & 1 else 0
        tt = int(msg.t) if ext & 2 else 0
        self.set(1, _stick(PWM_NEUTRAL + s), t_s)  # pitch
        self.set(2, _stick(PWM_NEUTRAL + tt), t_s)  # roll
        self.set(3, _stick(PWM_NEUTRAL + thr * (msg.z - 500)), t_s)  # throttle, z > 500 up
        self.set(4, _stick(PWM_NEUTRAL + rpy * msg.r), t_s)  # yaw
        self.set(5, _stick(PWM_NEUTRAL + rpy * msg.x), t_s)  # forward
        self.set(6, _stick(PWM_NEUTRAL + rpy * msg.y), t_s)  # lateral
        self.set(7, PWM_NEUTRAL, t_s)  # camera pan (no button held)
        self.set(8, PWM_NEUTRAL, t_s)  # camera tilt

    def apply_override(self, msg: Any, t_s: float) -> None:
        """RC_CHANNELS_OVERRIDE: 0 releases ch1-8, 65535 leaves ch1-8 unchanged; for ch9-18
        0 and 65535 leave it unchanged and 65534 releases."""
        for ch in range(1, N_RC + 1):
            v = int(getattr(msg, f"chan{ch}_raw"))
            if ch <= 8:
                if v == 0:
                    self.release(ch)
                    continue
                if v == UINT16_MAX:
                    continue
            else:
                if v in (0, UINT16_MAX):
                    continue
                if v == _RC_RELEASE_HIGH:
                    self.release(ch)
                    continue
            self.set(ch, v, t_s)


class PilotGain:
    """The joystick gain (joystick.cpp): JS_GAIN_DEFAULT at boot, stepped by the gain buttons.

    Attributes
    ----------
    value : float
        The gain in [0.1, 1].
    """

    def __init__(self, params: ParamStore) -> None:
        self._params = params
        p = params
        gmin, gmax = p.get("JS_GAIN_MIN"), p.get("JS_GAIN_MAX")
        steps = p.get("JS_GAIN_STEPS")
        gdef = p.get("JS_GAIN_DEFAULT")
        if steps <= 1 or (gmin - 0.01 < gdef < gmax + 0.01):
            gain = clamp(gdef, gmin, gmax)
        else:  # the setting nearest the middle, as ArduSub's init_joystick
            gain = gmin + (steps // 2 - 1) * (gmax - gmin) / (steps - 1)
        self.value = clamp(gain, 0.1, 1.0)

    def step(self, direction: int) -> str:
        """One step up (+1) or down (-1); the STATUSTEXT ArduSub announces it with."""
        p = self._params
        gmin = clamp(p.get("JS_GAIN_MIN"), 0.1, 0.8)
        gmax = clamp(p.get("JS_GAIN_MAX"), gmin, 1.0)
        steps = int(clamp(p.get("JS_GAIN_STEPS"), 1, 10))
        if steps == 1:
            self.value = clamp(p.get("JS_GAIN_DEFAULT"), gmin, gmax)
        else:
            self.value = clamp(self.value + direction * (gmax - gmin) / (steps - 1), gmin, gmax)
        return f"#Gain: {self.value * 100:2.0f}%"


class Buttons:
    """Edge detection of MANUAL_CONTROL.buttons: act when pressed, not while held."""

    def __init__(self) -> None:
        self._prev = 0

    def pressed(self, buttons: int) -> list[int]:
        """Numbers of the buttons newly pressed, in increasing order; none while shift is held."""
        new = buttons & ~self._prev
        self._prev = buttons
        if not new or buttons & (1 << _SHIFT_BUTTON):
            return []
        return [bit for bit in range(16) if new & (1 << bit)]
