"""``pilot``: how the pilot's sticks drive the vehicle while the app holds (issue 22 item 3).

Surge and sway (roll and pitch where not held) pass through as force demands, a fraction
(``gain``) of what the frame's thrusters can give on that axis, after ``deadband`` and
``expo``. The heave and yaw sticks move the held target at up to ``heave_rate_mps`` /
``yaw_rate_rad`` (rad/s; YAML ``yaw_rate_deg``, deg/s), changing that rate by at most
``heave_accel_mps2`` / ``yaw_accel_rad`` (rad/s²; YAML ``yaw_accel_deg``) so a released
stick stops the target within v²/2a. A stick past ``heave_takeover`` / ``yaw_takeover``
(fraction of travel; null: never) takes that axis over outright: the demand is then the
stick times the axis' ``controller.tau_limit``.
"""

from __future__ import annotations

import math
from typing import Annotated, Literal

from pydantic import Field
from pydantic.dataclasses import dataclass

from gcs.profile.gamepad import GamepadConfig
from gcs.profile.types import CONFIG, STRICT, NonNeg, Positive, Section, expect

__all__ = ["PilotConfig", "PilotGain", "Preset"]

Fraction = Annotated[float, STRICT, Field(ge=0, le=1), expect("a number in [0, 1]")]
Threshold = Annotated[float | None, STRICT, Field(gt=0, le=1), expect("a number in (0, 1] or null")]


@dataclass(frozen=True, config=CONFIG)
class PilotGain(Section):
    """``pilot.gain`` — full stick as a fraction of the frame's force (N) or moment (N·m) on each
    pass-through axis (roll and pitch pass through only where the profile does not hold them)."""
    surge: Fraction = 0.5
    sway: Fraction = 0.5
    roll: Fraction = 0.0
    pitch: Fraction = 0.0


@dataclass(frozen=True, config=CONFIG)
class Preset(Section):
    """``pilot.presets[]`` — a target a button (``preset_N``) sets: ``depth`` (m) and/or ``heading_deg``."""
    depth: Annotated[float | None, STRICT, Field(allow_inf_nan=False), expect("a number or null")] = None
    heading_rad: Annotated[float | None, STRICT, Field(allow_inf_nan=False), expect("a number or null")] = None


@dataclass(frozen=True, config=CONFIG)
class PilotConfig(Section):
    """``pilot`` — ``input``: ``none`` (scripted), ``gamepad`` (the pad at ``gamepad.index``: refuse
    to start without it), or ``auto`` (a pad if one is plugged in, else none; the TUI drives
    from its keys then); ``gcs run/dry-run --pilot FILE`` replays a file instead."""
    input: Literal["none", "gamepad", "auto"] = "none"
    deadband: Annotated[float, STRICT, Field(ge=0, lt=1), expect("a number in [0, 1)")] = 0.05
    expo: Fraction = 0.3  # 0: linear; 1: cubic (fine control near centre)
    gain: PilotGain = PilotGain()
    ramp_s: NonNeg = 2.0  # s for a pass-through demand to go from 0 to full (0: at once; see gcs.runtime.pilot_stage)
    heave_rate_mps: Positive = 0.2  # m/s at full stick
    heave_accel_mps2: Positive = 2.0  # a release stops the target in 1 cm at 0.2 m/s
    yaw_rate_rad: Positive = math.radians(30.0)  # rad/s at full stick
    yaw_accel_rad: Positive = math.radians(90.0)  # rad/s²: released at 30 deg/s it stops in 5 deg
    heave_takeover: Threshold = 0.9
    yaw_takeover: Threshold = 0.9
    tb_step_s: Positive = 0.5  # t_b up/down buttons
    presets: Annotated[tuple[Preset, ...], Field(max_length=9)] = ()
    gamepad: GamepadConfig = GamepadConfig()
