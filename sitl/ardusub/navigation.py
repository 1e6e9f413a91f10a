"""What the simulated autopilot estimates: depth (the EKF's), velocity, position.

The barometer's depth is ArduSub's: (Bar30 pressure - ground pressure) / (9800 *
BARO_SPEC_GRAV), with the ground pressure as the firmware keeps it
(:mod:`sitl.ardusub.barometer`: taken where the vehicle was powered on, re-zeroed when the
vehicle is above it, calibrated on command). The EKF's depth (GLOBAL_POSITION_INT.relative_alt,
LOCAL_POSITION_NED.z, ALT_HOLD) is a complementary filter: the EKF's vertical velocity
integrated and pulled towards the barometer's depth with the time constant
``SensorParams.ekf_depth_time_constant_s`` (figures and their sources there). Velocities
stand in for the EKF's and are the (delayed) truth. The home is the ArduPilot SITL default
site at sea level, so altitude = -depth. Without positioning the EKF never gets an origin
(no GPS underwater, no DVL): altitudes and lat/lon read 0. With a DVL, x/y are its
velocity dead-reckoned (they drift) and z = the EKF depth + the ~2 cm origin-vs-home
offset measured on ArduSub 4.7 SITL.
"""

from __future__ import annotations

import math
from collections.abc import Callable

from sitl.angles import wrap_pi
from sitl.ardusub.barometer import Barometer
from sitl.model import BlueROV2Sim
from sitl.params import GRAVITY_M_S2
from sitl.vehicle_params import ParamStore

__all__ = ["ARDUSUB_RHO_G", "ORIGIN_OFFSET_M", "Navigation", "ground_pressure_pa"]

#: LOCAL_POSITION_NED.z - (-GLOBAL_POSITION_INT.relative_alt) on the same physics (m):
#: "a steady ~2 cm (origin vs home)", ArduSub 4.7 SITL with GPS (ardusub-facts).
ORIGIN_OFFSET_M = 0.02

ARDUSUB_RHO_G = 9800.0  #: ArduSub's depth: (p - p_ground) / (9800 * BARO_SPEC_GRAV) (Pa/m)
_HOME_LAT_DEG = -35.363261
_HOME_LON_DEG = 149.165230
_EARTH_RADIUS_M = 6378137.0


def _no_offset(t_s: float) -> float:
    return 0.0


def ground_pressure_pa(sim: BlueROV2Sim, boot_depth_m: float = 0.0) -> float:
    """The pressure where the vehicle was powered on (Pa): the surface pressure plus the water
    column above ``boot_depth_m`` (m; 0: floating at the surface, as a vehicle is powered on).

    The hydrostatic value, not one noisy Bar30 reading: the firmware takes one reading, whose
    noise (``depth_noise_sigma_m``, 1 mm by default) is below anything the checks resolve,
    and drawing one here would shift the sensor's noise stream and every dry run's figures.
    """
    env = getattr(sim, "env_params", None)
    surface_pa = getattr(env, "surface_pressure_pa", None)
    if surface_pa is None:
        surface_pa = sim.sensors.pressure_pa.value - ARDUSUB_RHO_G * max(sim.depth_m, 0.0)
    rho = getattr(env, "water_density_kg_m3", ARDUSUB_RHO_G / GRAVITY_M_S2)
    return float(surface_pa) + float(rho) * GRAVITY_M_S2 * max(float(boot_depth_m), 0.0)


class Navigation:
    """Estimates from the simulated sensors (depth) and the truth (velocity, position).

    Parameters
    ----------
    sim : BlueROV2Sim
    params : ParamStore
        BARO_SPEC_GRAV is read at each depth estimate.
    ground_pa : float
        The pressure where the vehicle was powered on (Pa).
    saved_ground_pa : float or None
        A BARO<n>_GND_PRESS saved by an earlier calibration, used at boot instead.
    ekf_origin_s : float
        Time after boot when the EKF origin is set (s), with positioning.
    """

    def __init__(self, sim: BlueROV2Sim, params: ParamStore, ground_pa: float, ekf_origin_s: float,
                 saved_ground_pa: float | None = None) -> None:
        self._sim, self._params = sim, params
        #: the firmware's ground pressure and its rules (boot, re-zero above it, calibration)
        self.baro = Barometer(ground_pa, saved_ground_pa)
        self.ekf_origin_s = ekf_origin_s
        self.positioning = False  #: a DVL: the EKF gets an origin and x/y
        #: what the boot phase adds to the AHRS heading at a time (rad): :mod:`sitl.ardusub.boot`
        self.yaw_offset_rad: Callable[[float], float] = _no_offset
        self._ekf_depth: float | None = None
        self._xy = [0.0, 0.0]  # dead-reckoned from the DVL (m)
        self._dvl_t = -1.0
        self._vel_xy = (0.0, 0.0)

    def attitude(self, t_s: float) -> tuple[float, float, float]:
        """Roll, pitch, yaw (rad) as the autopilot has them at ``t_s``: the AHRS's, with the
        boot phase's heading offset (what the messages report and the modes hold)."""
        r, p, y = self._sim.sensors.attitude.value
        off = self.yaw_offset_rad(t_s)
        return (r, p, wrap_pi(y + off)) if off else (r, p, y)

    @property
    def ground_pa(self) -> float:
        """The barometer's ground pressure now (Pa)."""
        return self.baro.ground_pa

    def baro_depth_m(self) -> float:
        """The barometer's depth (m): (pressure - ground) / (9800 * BARO_SPEC_GRAV)."""
        s = self._sim.sensors.pressure_pa
        return (s.value - self.ground_pa) / (ARDUSUB_RHO_G * self._params.get("BARO_SPEC_GRAV"))

    def depth_estimate_m(self) -> float:
        """The EKF's depth (m, +down)."""
        return self.baro_depth_m() if self._ekf_depth is None else self._ekf_depth

    def update(self, dt: float) -> None:
        """One autopilot tick of ``dt`` s: the EKF depth filter and (with a DVL) dead reckoning."""
        baro = self.baro_depth_m()
        d = self._ekf_depth
        if d is None:
            self._ekf_depth = baro
        else:
            sens = self._sim.sensors
            tau = sens.params.ekf_depth_time_constant_s
            # the Bar30's value is the mean of the conversions since the last 10 Hz update, so
            # it describes the vehicle at depth_taken_s; carried to now with the vertical speed
            # (as the EKF fuses a delayed baro against its delayed state), it pulls without lag
            v = sens.down_speed_m_s.value
            age = max(0.0, sens.down_speed_m_s.t_s - sens.depth_taken_s)
            self._ekf_depth = d + v * dt + (baro + v * age - d) * min(1.0, dt / tau)
        if self.positioning:
            self._dead_reckon(dt)

    def _dead_reckon(self, dt: float) -> None:
        sens = self._sim.sensors
        ping = sens.dvl
        if ping.t_s != self._dvl_t:
            self._dvl_t = ping.t_s
            if ping.value is not None:  # a lost ping keeps the last velocity
                u, v, w = ping.value
                phi, theta, psi = sens.attitude.value
                cf, sf, ct, st, cp, sp = (math.cos(phi), math.sin(phi), math.cos(theta), math.sin(theta),
                                          math.cos(psi), math.sin(psi))
                self._vel_xy = (cp * ct * u + (cp * st * sf - sp * cf) * v + (cp * st * cf + sp * sf) * w,
                                sp * ct * u + (sp * st * sf + cp * cf) * v + (sp * st * cf - cp * sf) * w)
        self._xy[0] += self._vel_xy[0] * dt
        self._xy[1] += self._vel_xy[1] * dt

    def local_position_m(self) -> tuple[float, float, float]:
        """LOCAL_POSITION_NED x, y (dead-reckoned), z (EKF depth + origin offset) (m)."""
        return self._xy[0], self._xy[1], self.depth_estimate_m() + ORIGIN_OFFSET_M

    def dvl_velocity_ned(self) -> tuple[float, float, float]:
        """The DVL's NED velocity (m/s) as the EKF holds it; vertical from the EKF."""
        return self._vel_xy[0], self._vel_xy[1], self._sim.sensors.down_speed_m_s.value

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
        """True once the EKF origin is set: ``ekf_origin_s`` after boot, with positioning only."""
        return self.positioning and t_s >= self.ekf_origin_s

    def altitude_m(self, t_s: float) -> float:
        """Altitude above home (m, negative underwater); 0 until the EKF origin is set."""
        return -self.depth_estimate_m() if self.ekf_origin_set(t_s) else 0.0

    def lat_lon_e7(self, t_s: float) -> tuple[int, int]:
        """Latitude and longitude (degE7); (0, 0) until the EKF origin is set."""
        if not self.ekf_origin_set(t_s):
            return 0, 0
        x, y = self._xy
        lat = _HOME_LAT_DEG + math.degrees(x / _EARTH_RADIUS_M)
        lon = _HOME_LON_DEG + math.degrees(y / (_EARTH_RADIUS_M * math.cos(math.radians(_HOME_LAT_DEG))))
        return int(round(lat * 1e7)), int(round(lon * 1e7))
