"""The simulated ArduSub autopilot, one module per concern.

- :mod:`~sitl.ardusub.vehicle`: :class:`ArduSubVehicle`, which composes the parts below
  and runs the 100 Hz loop;
- :mod:`~sitl.ardusub.link`: the ground-station links (codec, streams, queue) and signing;
- :mod:`~sitl.ardusub.protocol`: the messages it acts on (pilot input, commands,
  parameters, targets, SETUP_SIGNING);
- :mod:`~sitl.ardusub.rc_input`: RC overrides, the pilot gain, joystick buttons;
- :mod:`~sitl.ardusub.modes` and :mod:`~sitl.ardusub.control`: the flight modes, their
  controllers and the motor output;
- :mod:`~sitl.ardusub.failsafes`, :mod:`~sitl.ardusub.battery`,
  :mod:`~sitl.ardusub.navigation` (depth estimate, velocity, position);
- :mod:`~sitl.ardusub.messages`: the telemetry builders.
"""

from sitl.ardusub.link import Link
from sitl.ardusub.modes import MODE_NAMES, SIMULATED_MODES, Mode
from sitl.ardusub.protocol import FORCE_ARM_MAGIC
from sitl.ardusub.vehicle import ArduSubVehicle

__all__ = ["ArduSubVehicle", "Mode", "MODE_NAMES", "SIMULATED_MODES", "FORCE_ARM_MAGIC", "Link"]
