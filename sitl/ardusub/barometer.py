"""ArduSub's barometer ground pressure: taken at power-on, re-zeroed above it, calibrated on command.

What the firmware does (ArduPilot 90700977, read in its source):

- **At boot** ``Sub::init_ardupilot`` (ArduSub/system.cpp) calls ``barometer.calibrate(false)``.
  ``AP_Baro::calibrate`` (libraries/AP_Baro/AP_Baro.cpp) stores the averaged pressure only
  when ``save`` is true, so at boot the ground pressure is the *saved* BARO<n>_GND_PRESS if
  one was ever saved, and otherwise (0, a fresh board) ``AP_Baro::update`` sets it to the
  first reading: the pressure where the vehicle was powered on. A vehicle powered on at
  0.3 m with nothing saved reads 0 there.
- **Above it** ``Sub::read_barometer`` (ArduSub/sensors.cpp, 10 Hz, armed or not): when the
  primary barometer's altitude is positive (pressure below its ground pressure),
  ``AP_Baro::update_calibration`` sets every healthy sensor's ground pressure to its
  current pressure (not saved) and, at most once every 10 s (``_last_notify_ms`` starts at 0
  at power-on), announces each BARO<n>_GND_PRESS to the stations (PARAM_VALUE). So the
  firmware's own depth never stays negative: a vehicle booted at 0.3 m re-zeros on its way
  up; what a station that converts SCALED_PRESSURE<n> itself sees depends on those
  announcements (or on reading the parameter again).
- **On command** MAV_CMD_PREFLIGHT_CALIBRATION with param3 = 1:
  ``GCS_MAVLINK::handle_command_preflight_calibration`` (GCS_Common.cpp) refuses while armed
  with "Disarm to allow calibration" (NOTICE, FAILED) before ArduSub's own
  ``GCS_MAVLINK_Sub::_handle_command_preflight_calibration_baro`` (ArduSub/GCS_MAVLink_Sub.cpp,
  whose "Disarm before calibration." is behind that same test), which refuses when
  ``Sub::control_check_barometer`` fails ("Depth sensor is not connected." / "Depth sensor
  error.", FAILED) and else runs ``calibrate(true)`` and answers ACCEPTED. ``calibrate``
  blocks the main loop: "Calibrating barometer", 10 settling reads 100 ms apart (plus a
  10 ms poll each), then 5 reads 100 ms apart averaged, saved with ``set_and_save`` (each
  save announces the new BARO<n>_GND_PRESS, ``AP_Param::save_sync``), "Barometer <n>
  calibration complete". Meanwhile only the delay callback runs
  (``AP_Vehicle::scheduler_delay_callback``), which sends HEARTBEAT but no telemetry
  streams (``GCS_MAVLINK::should_send_message_in_delay_callback``); the COMMAND_ACK comes
  after ``calibrate`` returns, ~1.6 s after the command.

The simulated vehicle has one Bar30, the primary, whose pressure both SCALED_PRESSURE and
SCALED_PRESSURE2 carry; BARO1_GND_PRESS and BARO2_GND_PRESS are kept equal. Pure: time is
an argument.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

__all__ = ["Barometer", "Calibration", "BARO_PARAMS", "UPDATE_PERIOD_S", "NOTIFY_PERIOD_S", "CALIBRATION_S",
           "SETTLE_S", "SAMPLE_PERIOD_S", "SAMPLES"]

#: the ground-pressure parameters the vehicle announces (one per barometer)
BARO_PARAMS = ("BARO1_GND_PRESS", "BARO2_GND_PRESS")
#: Sub::update_altitude, hence read_barometer, runs at 10 Hz (ArduSub/Sub.cpp scheduler table)
UPDATE_PERIOD_S = 0.1
#: AP_Baro::update_calibration notifies at most every 10 s (``now - _last_notify_ms > 10000``)
NOTIFY_PERIOD_S = 10.0
#: AP_Baro::calibrate: 10 settling reads, each a 10 ms poll and a 100 ms delay ...
SETTLE_S = 10 * 0.11
#: ... then 5 reads 100 ms apart, averaged
SAMPLE_PERIOD_S = 0.1
SAMPLES = 5
#: from the command to its COMMAND_ACK (s)
CALIBRATION_S = SETTLE_S + SAMPLES * SAMPLE_PERIOD_S


@dataclass
class Calibration:
    """One MAV_CMD_PREFLIGHT_CALIBRATION under way: who asked, when, the reads so far."""

    start_s: float
    link: int
    sysid: int
    compid: int
    samples: list[float] = field(default_factory=list)

    @property
    def done_s(self) -> float:
        """When ``calibrate(true)`` returns and the ACK goes out (s after power-on)."""
        return self.start_s + CALIBRATION_S


class Barometer:
    """The ground pressure of the primary barometer and the firmware's rules for it.

    Parameters
    ----------
    power_on_pa : float
        The pressure where the vehicle was powered on (Pa): the ground pressure when nothing
        was saved.
    saved_pa : float or None
        BARO<n>_GND_PRESS saved by an earlier ``calibrate(true)`` (a real vehicle keeps it
        across reboots); used at boot instead of ``power_on_pa`` when positive.
    """

    def __init__(self, power_on_pa: float, saved_pa: float | None = None) -> None:
        self.saved_pa = saved_pa if saved_pa is not None and math.isfinite(saved_pa) and saved_pa > 0 else None
        self.ground_pa = self.saved_pa if self.saved_pa is not None else float(power_on_pa)
        self.calibration: Calibration | None = None
        self._last_notify_s = 0.0  # AP_Baro::_last_notify_ms is 0 at power-on
        self._next_read_s = UPDATE_PERIOD_S
        #: times (s) the ground pressure was re-zeroed above it, and announced
        self.rezeroed = 0
        self.announced = 0

    @property
    def calibrating(self) -> bool:
        """True while ``calibrate(true)`` blocks the main loop."""
        return self.calibration is not None

    def start_calibration(self, t_s: float, link: int, sysid: int, compid: int) -> None:
        """Begin ``calibrate(true)`` at ``t_s`` for the station (``sysid``, ``compid``) on ``link``."""
        self.calibration = Calibration(t_s, link, sysid, compid)

    def update(self, t_s: float, pressure_pa: float) -> tuple[bool, Calibration | None]:
        """One autopilot tick at ``t_s`` with the primary's reading ``pressure_pa`` (Pa).

        Returns (announce, finished): ``announce`` when BARO<n>_GND_PRESS is to be sent to
        every station now; ``finished`` the calibration that completed at this tick (its ACK
        is due), else None.
        """
        cal = self.calibration
        if cal is not None:  # the main loop is blocked: no read_barometer
            k = len(cal.samples)
            if k < SAMPLES and t_s >= cal.start_s + SETTLE_S + k * SAMPLE_PERIOD_S - 1e-9:
                cal.samples.append(float(pressure_pa))
            if t_s < cal.done_s - 1e-9:
                return False, None
            self.calibration = None
            if cal.samples:
                self.ground_pa = self.saved_pa = sum(cal.samples) / len(cal.samples)
            self._next_read_s = (math.floor(t_s / UPDATE_PERIOD_S + 1e-6) + 1) * UPDATE_PERIOD_S
            return True, cal
        if t_s < self._next_read_s - 1e-9:
            return False, None
        self._next_read_s = (math.floor(t_s / UPDATE_PERIOD_S + 1e-6) + 1) * UPDATE_PERIOD_S
        if not pressure_pa < self.ground_pa:  # altitude (ground - p) / (9800 sg) not positive
            return False, None
        self.ground_pa = float(pressure_pa)
        self.rezeroed += 1
        if t_s - self._last_notify_s > NOTIFY_PERIOD_S:
            self._last_notify_s = t_s
            self.announced += 1
            return True, None
        return False, None
