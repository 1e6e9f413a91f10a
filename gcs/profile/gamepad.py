"""``pilot.gamepad``: which pad and how its sticks and buttons map (issue 22 item 4).

Names are SDL's GameController names (``SDL_GameControllerGetAxisFromString`` /
``...GetButtonFromString``), so one mapping reads an Xbox, PlayStation or Logitech pad alike
(SDL's ``a`` is the bottom face button on each). Read by :mod:`gcs.pilot.gamepad`.

Unmapped is stored as the string ``"none"`` (YAML ``null`` is read as it): the profile's dump
leaves None values out, so a stored None would come back as the default on reload.
"""

from __future__ import annotations

import re
from typing import Annotated, Any, Self

from pydantic import BeforeValidator, Field, model_validator
from pydantic.dataclasses import dataclass

from gcs.pilot import ACTIONS, STICK_AXES
from gcs.profile.types import CONFIG, STRICT, Section, did_you_mean, expect, fail, show

__all__ = ["GamepadConfig", "GamepadAxes", "GamepadButtons", "SDL_AXES", "SDL_BUTTONS", "UNMAPPED", "axis_source"]

UNMAPPED = "none"
#: SDL's GameController axes: sticks -32768..32767 (y + down), triggers 0..32767
SDL_AXES = ("leftx", "lefty", "rightx", "righty", "lefttrigger", "righttrigger")
#: SDL's GameController buttons (SDL 2.0.14+)
SDL_BUTTONS = ("a", "b", "x", "y", "back", "guide", "start", "leftstick", "rightstick", "leftshoulder",
               "rightshoulder", "dpup", "dpdown", "dpleft", "dpright", "misc1", "paddle1", "paddle2", "paddle3",
               "paddle4", "touchpad")
_PRESET = re.compile(r"preset_([1-9])")
_VEHICLE = re.compile(r"vehicle_(0|[1-9]\d?)")
_CHOICES = (*ACTIONS, *(f"preset_{n}" for n in range(1, 10)), *(f"vehicle_{n}" for n in range(16)), UNMAPPED)


def axis_source(spec: str) -> tuple[str, float] | None:
    """``"-righty"`` as ``("righty", -1.0)``; :data:`UNMAPPED` as None. Pure."""
    if spec == UNMAPPED:
        return None
    return (spec[1:], -1.0) if spec.startswith("-") else (spec, 1.0)


def _axis(value: Any) -> Any:
    if value is None or value == UNMAPPED:
        return UNMAPPED
    if isinstance(value, str) and value.removeprefix("-") in SDL_AXES:
        return value
    hint = did_you_mean(value.removeprefix("-"), SDL_AXES) if isinstance(value, str) else ""
    fail(f"expected an SDL axis ({', '.join(SDL_AXES)}), a leading '-' inverting it, or null, got {show(value)}{hint}")


def _action(value: Any) -> Any:
    if value is None:
        return UNMAPPED
    if isinstance(value, str):
        vehicle = _VEHICLE.fullmatch(value)
        if value in ACTIONS or value == UNMAPPED or _PRESET.fullmatch(value) or (vehicle and int(vehicle[1]) < 16):
            return value
    hint = did_you_mean(value, _CHOICES) if isinstance(value, str) else ""
    fail(f"expected an action ({', '.join(ACTIONS)}, preset_1..preset_9), vehicle_0..vehicle_15 (the vehicle's "
         f"button N) or null, got {show(value)}{hint}")


Axis = Annotated[str, BeforeValidator(_axis)]
Action = Annotated[str, BeforeValidator(_action)]


@dataclass(frozen=True, config=CONFIG)
class GamepadAxes(Section):
    """``pilot.gamepad.axes`` — pilot axis (:data:`gcs.pilot.STICK_AXES`) -> SDL axis, ``-`` inverted, or null.

    Default: QGroundControl's ArduSub layout ("mode 2" for a sub): left stick heave and yaw, right
    stick surge and sway. SDL's y is + down, so ``lefty`` is + when the stick is pulled toward the
    pilot: heave + is down (dive); ``-righty``: right stick up is surge + (forward)."""
    surge: Axis = "-righty"
    sway: Axis = "rightx"
    heave: Axis = "lefty"
    yaw: Axis = "leftx"
    roll: Axis = UNMAPPED
    pitch: Axis = UNMAPPED

    @model_validator(mode="after")
    def _each_axis_once(self) -> Self:
        seen: dict[str, str] = {}
        for name in STICK_AXES:
            if (source := axis_source(getattr(self, name))) is not None:
                if source[0] in seen:  # one stick moving two pilot axes is a slip, never a layout
                    fail(f"{source[0]} already drives {seen[source[0]]}", name)
                seen[source[0]] = name
        return self

    def items(self) -> list[tuple[str, str, float]]:
        """(pilot axis, SDL axis, sign) for each mapped axis, in :data:`STICK_AXES` order."""
        return [(name, *src) for name in STICK_AXES if (src := axis_source(getattr(self, name))) is not None]


@dataclass(frozen=True, config=CONFIG)
class GamepadButtons(Section):
    """``pilot.gamepad.buttons`` — SDL button -> an app action (:data:`gcs.pilot.ACTIONS`, ``preset_N``:
    ``pilot.presets[N-1]``), ``vehicle_N`` (held: bit N of MANUAL_CONTROL.buttons, the vehicle's own
    BTNn_FUNCTION) or null (unmapped). A key given replaces that button's default; the others stay.

    The ``vehicle_N`` defaults are ArduSub's own functions on the buttons its defaults put them on
    (``Sub::default_js_buttons`` in ArduSub/joystick.cpp assigns BTNn_FUNCTION for button n as
    QGroundControl numbers SDL's buttons: a=0 ... dpright=14): camera tilt and lights only. Never by
    default a bit whose ArduSub default changes flight mode (1-3: manual, depth hold, stabilize) or
    arms / disarms (4, 6): the app owns the mode and arming, and a mode change would take the
    vehicle out of the app's MANUAL mode. Nor shift (5: its trims move ArduSub's roll/pitch
    targets), input hold (8: it adds a held offset to every stick the app sends), or gain (11, 12:
    on dpup / dpdown, the app's t_b buttons here; ArduSub's gain also scales every axis the app
    sends). Map one explicitly (``b: vehicle_11``) if the vehicle's parameters make it safe."""
    a: Action = "hold"
    b: Action = UNMAPPED
    x: Action = "preset_1"
    y: Action = "preset_2"
    back: Action = "disarm"
    guide: Action = UNMAPPED
    start: Action = "arm"
    leftstick: Action = "vehicle_7"  # ArduSub default BTN7: mount_center (camera tilt centre)
    rightstick: Action = UNMAPPED
    leftshoulder: Action = "vehicle_9"  # BTN9: mount_tilt_down
    rightshoulder: Action = "vehicle_10"  # BTN10: mount_tilt_up
    dpup: Action = "tb_up"
    dpdown: Action = "tb_down"
    dpleft: Action = "vehicle_13"  # BTN13: lights1_dimmer
    dpright: Action = "vehicle_14"  # BTN14: lights1_brighter
    misc1: Action = UNMAPPED
    paddle1: Action = UNMAPPED
    paddle2: Action = UNMAPPED
    paddle3: Action = UNMAPPED
    paddle4: Action = UNMAPPED
    touchpad: Action = UNMAPPED

    def actions(self) -> dict[str, str]:
        """{SDL button: app action} (``vehicle_N`` and unmapped left out)."""
        return {b: v for b in SDL_BUTTONS if (v := getattr(self, b)) != UNMAPPED and not _VEHICLE.fullmatch(v)}

    def vehicle_bits(self) -> dict[str, int]:
        """{SDL button: the MANUAL_CONTROL.buttons bit (0..15) it holds}."""
        return {b: int(m[1]) for b in SDL_BUTTONS if (m := _VEHICLE.fullmatch(getattr(self, b)))}


@dataclass(frozen=True, config=CONFIG)
class GamepadConfig(Section):
    """``pilot.gamepad`` — ``index``: the pad to use, in SDL's order of the game controllers
    present (0: the first); ``axes`` and ``buttons``: the mapping (see those sections)."""
    index: Annotated[int, STRICT, Field(ge=0, le=15), expect("an integer in 0..15")] = 0
    axes: GamepadAxes = GamepadAxes()
    buttons: GamepadButtons = GamepadButtons()
