"""ArduSub's pilot-input and GCS failsafes (failsafe.cpp), as state and decisions.

:class:`Failsafes` only decides; the vehicle carries out a :class:`Trigger` (announce,
neutral sticks, disarm, change mode), so the order of effects stays ArduSub's.
"""

from __future__ import annotations

from dataclasses import dataclass

from sitl.ardusub.modes import Mode
from sitl.vehicle_params import ParamStore

__all__ = ["Trigger", "Failsafes"]

_EPS_S = 1e-9  # a timeout reached in whole ticks counts as reached


@dataclass(frozen=True)
class Trigger:
    """What a failsafe that just fired asks for, in this order.

    Attributes
    ----------
    text : str
        The critical STATUSTEXT announcing it.
    neutral_sticks : bool
        Set channels 1-6 to 1500 us.
    disarm : bool
    mode : int or None
        Switch to this mode.
    """

    text: str
    neutral_sticks: bool = False
    disarm: bool = False
    mode: int | None = None


class Failsafes:
    """FS_PILOT_INPUT (no pilot input for FS_PILOT_TIMEOUT) and FS_GCS_ENABLE (no GCS
    heartbeat for FS_GCS_TIMEOUT), checked once a tick while armed.

    Attributes
    ----------
    pilot, gcs : bool
        The failsafe has fired and not yet cleared (new input / a heartbeat clears it).
    """

    def __init__(self, params: ParamStore) -> None:
        self._params = params
        self.pilot = False
        self.gcs = False
        self._last_pilot_input_s: float | None = None
        self._last_gcs_s: float | None = None
        self._arm_time_s = 0.0

    @property
    def active(self) -> bool:
        """Any failsafe fired and not yet cleared (HEARTBEAT system_status CRITICAL)."""
        return self.pilot or self.gcs

    def gcs_seen(self, t_s: float) -> None:
        """A heartbeat (or pilot input) from our GCS at ``t_s``."""
        self._last_gcs_s = t_s
        self.gcs = False

    def pilot_input(self, t_s: float) -> None:
        """Pilot input from our GCS at ``t_s`` (also counts as the GCS being there)."""
        self._last_pilot_input_s = t_s
        self.pilot = False
        self.gcs_seen(t_s)

    def armed(self, t_s: float) -> None:
        """The vehicle armed at ``t_s``: the pilot timeout counts from here."""
        self._arm_time_s = t_s
        self.pilot = False

    def check_pilot(self, t_s: float, armed: bool) -> Trigger | None:
        """The pilot-input failsafe at ``t_s``: a Trigger when it fires now."""
        p = self._params
        action = int(p.get("FS_PILOT_INPUT"))
        if action == 0:
            self.pilot = False
            return None
        if not armed or self.pilot:
            return None
        last = max(self._last_pilot_input_s or 0.0, self._arm_time_s)
        if t_s - last < p.get("FS_PILOT_TIMEOUT") - _EPS_S:
            return None
        self.pilot = True
        return Trigger("Lost manual control", neutral_sticks=True, disarm=action == 2)

    def check_gcs(self, t_s: float, armed: bool, gcs_sysid: int) -> Trigger | None:
        """The GCS failsafe at ``t_s``: a Trigger when it fires now."""
        p = self._params
        action = int(p.get("FS_GCS_ENABLE"))
        if action == 0 or self._last_gcs_s is None:
            self.gcs = False
            return None
        if not armed or self.gcs or t_s - self._last_gcs_s < p.get("FS_GCS_TIMEOUT") - _EPS_S:
            return None
        self.gcs = True
        mode = {3: Mode.ALT_HOLD, 4: Mode.SURFACE}.get(action)
        return Trigger(f"MYGCS: {gcs_sysid}, heartbeat lost", disarm=action == 2, mode=mode)
