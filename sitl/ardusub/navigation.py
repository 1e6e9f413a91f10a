"""What the simulated autopilot estimates: depth from the barometer, velocity, position.

Depth is ArduSub's: (Bar30 pressure - ground pressure) / (9800 * BARO_SPEC_GRAV), with the
ground pressure taken as the sim's surface pressure (a boot-time calibration done at the
surface). Velocities stand in for the EKF's and are the truth. The home is the ArduPilot
SITL default site at sea level, so altitude = -depth; positions read 0 until the EKF
origin is set.
"""

from __future__ import annotations

import math

from sitl.model import BlueROV2Sim
from sitl.vehicle_params import ParamStore

__all__ = ["ARDUSUB_RHO_G", "Navigation", "ground_pressure_pa"]

ARDUSUB_RHO_G = 9800.0  #: ArduSub's depth: (p - p_ground) / (9800 * BARO_SPEC_GRAV) (Pa/m)
_HOME_LAT_DEG = -35.363261
_HOME_LON_DEG = 149.165230
_EARTH_RADIUS_M = 6378137.0


def ground_pressure_pa(sim: BlueROV2Sim) -> float:
    """The boot calibration (Pa): the surface pressure, as if calibrated before the dive."""
    env = getattr(sim, "env_params", None)
    surface_pa = getattr(env, "surface_pressure_pa", None)
    if surface_pa is None:
        surface_pa = sim.sensors.pressure_pa.value - ARDUSUB_RHO_G * max(sim.depth_m, 0.0)
    return float(surface_pa)


class Navigation:
    """Estimates from the simulated sensors (depth) and the truth (velocity, position).

    Parameters
    ----------
    sim : BlueROV2Sim
    params : ParamStore
        BARO_SPEC_GRAV is read at each depth estimate.
    ground_pa : float
        The boot calibration of the barometer (Pa).
    ekf_origin_s : float
        Time after boot when the EKF origin is set (s).
    """

    def __init__(self, sim: BlueROV2Sim, params: ParamStore, ground_pa: float, ekf_origin_s: float) -> None:
        self._sim, self._params = sim, params
        self.ground_pa = ground_pa
        self.ekf_origin_s = ekf_origin_s

    def depth_estimate_m(self) -> float:
        """ArduSub's depth (m): (pressure - ground) / (9800 * BARO_SPEC_GRAV)."""
        s = self._sim.sensors.pressure_pa
        return (s.value - self.ground_pa) / (ARDUSUB_RHO_G * self._params.get("BARO_SPEC_GRAV"))

    def down_speed_m_s(self) -> float:
        """Vertical speed (m/s, +down): the EKF's estimate, taken from the truth here."""
        _x, _y, _z, phi, theta, _psi = self._sim.eta.tolist()
        u, v, w = self._sim.nu.tolist()[:3]
        cphi, sphi, cth, sth = math.cos(phi), math.sin(phi), math.cos(theta), math.sin(theta)
        return -sth * u + cth * sphi * v + cth * cphi * w

    def world_velocity(self) -> tuple[float, float, float]:
        """NED velocity (m/s)."""
        _x, _y, _z, phi, theta, psi = self._sim.eta.tolist()
        u, v, w = self._sim.nu.tolist()[:3]
        cf, sf, ct, st, cp, sp = (math.cos(phi), math.sin(phi), math.cos(theta), math.sin(theta),
                                  math.cos(psi), math.sin(psi))
        vn = cp * ct * u + (cp * st * sf - sp * cf) * v + (cp * st * cf + sp * sf) * w
        ve = sp * ct * u + (sp * st * sf + cp * cf) * v + (sp * st * cf - cp * sf) * w
        vd = -st * u + ct * sf * v + ct * cf * w
        return vn, ve, vd

    def ekf_origin_set(self, t_s: float) -> bool:
        """True once the EKF origin is set (``ekf_origin_s`` after boot)."""
        return t_s >= self.ekf_origin_s

    def altitude_m(self, t_s: float) -> float:
        """Altitude above home (m, negative underwater); 0 until the EKF origin is set."""
        return -self.depth_estimate_m() if self.ekf_origin_set(t_s) else 0.0

    def lat_lon_e7(self, t_s: float) -> tuple[int, int]:
        """Latitude and longitude (degE7); (0, 0) until the EKF origin is set."""
        if not self.ekf_origin_set(t_s):
            return 0, 0
        x, y = self._sim.eta.tolist()[:2]
        lat = _HOME_LAT_DEG + math.degrees(x / _EARTH_RADIUS_M)
        lon = _HOME_LON_DEG + math.degrees(y / (_EARTH_RADIUS_M * math.cos(math.radians(_HOME_LAT_DEG))))
        return int(round(lat * 1e7)), int(round(lon * 1e7))
