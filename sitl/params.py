"""Parameters of the simulated BlueROV2, its thrusters, its environment and its sensors.

All values are SI (m, kg, s, N, N·m, Pa, rad). Frames: NED world frame; body frame x forward,
y starboard, z down (Fossen 2011), origin at the centre of buoyancy (CO = CB).

Every dataclass is frozen and has ``from_dict(d, path="")`` which validates a mapping (for
example a section of a YAML profile): unknown keys and bad values raise ``ValueError`` naming
the key path and what was expected, e.g. ``"sim.vehicle.mass: expected a positive number,
got -3"``. Keys that are absent keep their defaults.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from typing import Any, Callable

__all__ = ["VehicleParams", "ThrusterParams", "EnvParams", "SensorParams", "GRAVITY_M_S2"]

#: Standard gravity (m/s^2), used for pressure and to turn W, B into masses where needed.
GRAVITY_M_S2 = 9.81


# --- validation helpers -----------------------------------------------------------------

def _is_number(x: Any) -> bool:
    return isinstance(x, (int, float)) and not isinstance(x, bool) and math.isfinite(x)


def _scalar(pred: Callable[[float], bool], what: str):
    def check(key: str, value: Any) -> float:
        if not _is_number(value) or not pred(float(value)):
            raise ValueError(f"{key}: expected {what}, got {value!r}")
        return float(value)

    check.what = what  # type: ignore[attr-defined]
    return check


def _vector(n: int, pred: Callable[[float], bool], what: str):
    def check(key: str, value: Any) -> tuple[float, ...]:
        ok = (
            isinstance(value, (list, tuple))
            and len(value) == n
            and all(_is_number(v) and pred(float(v)) for v in value)
        )
        if not ok:
            raise ValueError(f"{key}: expected a sequence of {n} {what}, got {value!r}")
        return tuple(float(v) for v in value)

    return check


def _optional(inner):
    def check(key: str, value: Any):
        if value is None:
            return None
        try:
            return inner(key, value)
        except ValueError as exc:
            raise ValueError(f"{exc} (or null)") from None

    return check


_positive = _scalar(lambda v: v > 0, "a positive number")
_nonneg = _scalar(lambda v: v >= 0, "a non-negative number")
_any_number = _scalar(lambda v: True, "a number")
_vec3 = _vector(3, lambda v: True, "numbers")
_vec3_nonneg = _vector(3, lambda v: v >= 0, "non-negative numbers")
_vec3_pos = _vector(3, lambda v: v > 0, "positive numbers")
_vec6_nonpos = _vector(6, lambda v: v <= 0, "non-positive numbers (Fossen's hydrodynamic derivatives)")


def _checked(checker, **kw):
    """A dataclass field carrying its validator in the metadata."""
    return field(metadata={"check": checker}, **kw)


class _FromDict:
    """Mixin giving frozen dataclasses a validating ``from_dict``."""

    @classmethod
    def from_dict(cls, d: dict, path: str = ""):
        """Build from a mapping, validating every key.

        Parameters
        ----------
        d : dict
            Keys are field names; absent keys keep their defaults.
        path : str
            Dotted prefix used in error messages (e.g. ``"sim.vehicle"``).

        Raises
        ------
        ValueError
            On an unknown key or a bad value, naming ``path.key`` and what was expected.
        """
        prefix = f"{path}." if path else ""
        if not isinstance(d, dict):
            raise ValueError(f"{path or '<root>'}: expected a mapping, got {d!r}")
        fields = {f.name: f for f in dataclasses.fields(cls)}
        values = {}
        for key, value in d.items():
            if key not in fields:
                known = ", ".join(sorted(fields))
                raise ValueError(f"{prefix}{key}: unknown key (expected one of: {known})")
            values[key] = fields[key].metadata["check"](f"{prefix}{key}", value)
        obj = cls(**values)
        obj._check_consistency(path)  # type: ignore[attr-defined]
        return obj

    def _check_consistency(self, path: str) -> None:  # overridden where fields interact
        return None


# --- vehicle ------------------------------------------------------------------------------

@dataclass(frozen=True)
class VehicleParams(_FromDict):
    """Rigid-body and hydrodynamic parameters of a standard (6-thruster) BlueROV2.

    Defaults are the widely used set of Wu (2018), "6-DoF Modelling and Control of a
    Remotely Operated Vehicle", MSc thesis, Flinders University (also used by
    OsloMet-OceanLab/BlueROV2). Hydrodynamic derivatives follow Fossen's sign convention
    (added mass and damping derivatives are negative; D = -diag(X_u, ...) is positive).

    Attributes
    ----------
    mass : float
        Mass m (kg).
    weight_n, buoyancy_n : float
        Weight W and buoyancy B (N) in water of density ``buoyancy_ref_density_kg_m3``;
        B > W, slightly positively buoyant. B is scaled with the environment's density.
    r_g_m, r_b_m : tuple of 3 floats
        Centres of gravity and buoyancy in the body frame (m); r_g below r_b gives the
        righting moment in roll and pitch.
    inertia_kg_m2 : tuple of 3 floats
        Principal moments of inertia Ixx, Iyy, Izz about the body origin (kg m^2) (the
        reference lists them without a point; the parallel-axis difference to the CG,
        m z_g^2 = 0.005 kg m^2, is within the uncertainty of the set).
    added_mass : tuple of 6 floats
        X_udot, Y_vdot, Z_wdot, K_pdot, M_qdot, N_rdot (kg, kg m^2), M_A = -diag(...).
    linear_damping : tuple of 6 floats
        X_u, Y_v, Z_w, K_p, M_q, N_r (N s/m, N m s/rad).
    quadratic_damping : tuple of 6 floats
        X_u|u|, Y_v|v|, Z_w|w|, K_p|p|, M_q|q|, N_r|r| (N s^2/m^2, N m s^2/rad^2).
    added_mass_coriolis_scale : float
        Factor in [0, 1] on the added-mass Coriolis-centripetal term C_A(nu_r) nu_r (1 = the
        full Fossen model). With the Wu set and full C_A, the Munk moment
        (Z_wdot - X_udot) u w exceeds the righting moment z_g W above a surge speed of
        sqrt(z_g W / (X_udot - Z_wdot)) ~ 0.5 m/s, and the vehicle tumbles in pitch; a real
        BlueROV2 (a bluff, separated-flow body) does not. A smaller factor keeps the term's
        skew-symmetry (energy is still conserved) while moving that threshold up.
    height_m : float
        Vertical extent used for the surface model: buoyancy falls linearly to zero as the
        vehicle emerges over this height (so at rest it floats at z = -h (1 - W/B) ~ -4 mm).
    """

    mass: float = _checked(_positive, default=11.5)
    weight_n: float = _checked(_positive, default=112.8)
    buoyancy_n: float = _checked(_nonneg, default=114.8)
    buoyancy_ref_density_kg_m3: float = _checked(_positive, default=1000.0)
    r_g_m: tuple = _checked(_vec3, default=(0.0, 0.0, 0.02))
    r_b_m: tuple = _checked(_vec3, default=(0.0, 0.0, 0.0))
    inertia_kg_m2: tuple = _checked(_vec3_pos, default=(0.16, 0.16, 0.16))
    added_mass: tuple = _checked(_vec6_nonpos, default=(-5.5, -12.7, -14.57, -0.12, -0.12, -0.12))
    linear_damping: tuple = _checked(_vec6_nonpos, default=(-4.03, -6.22, -5.18, -0.07, -0.07, -0.07))
    quadratic_damping: tuple = _checked(
        _vec6_nonpos, default=(-18.18, -21.66, -36.99, -1.55, -1.55, -1.55)
    )
    added_mass_coriolis_scale: float = _checked(
        _scalar(lambda v: 0.0 <= v <= 1.0, "a number in [0, 1]"), default=1.0
    )
    height_m: float = _checked(_positive, default=0.25)


# --- thrusters ----------------------------------------------------------------------------

# Standard BlueROV2 frame, from the open Gazebo models, converted from the ROS frame
# (x fwd, y left, z up) to the NED body frame (x fwd, y starboard, z down): (x, -y, -z).
_DEFAULT_POSITIONS = (
    (0.14, 0.092, 0.0),     # T1 front starboard
    (0.14, -0.092, 0.0),    # T2 front port
    (-0.15, 0.092, 0.0),    # T3 rear starboard
    (-0.15, -0.092, 0.0),   # T4 rear port
    (0.0, 0.109, -0.077),   # T5 vertical starboard
    (0.0, -0.109, -0.077),  # T6 vertical port
)
_S = math.sqrt(0.5)
# Direction of the force for a POSITIVE motor output (PWM > 1500), chosen so that each
# motor agrees with ArduSub's vectored-frame factors (AP_Motors6DOF): e.g. M1 has
# forward -1, lateral +1, yaw +1, so positive M1 must push -X, +Y and give +N; the
# vertical thrusters have throttle -1 (throttle > 0 is up) so positive pushes down (+Z).
_DEFAULT_DIRECTIONS = (
    (-_S, _S, 0.0),
    (-_S, -_S, 0.0),
    (_S, _S, 0.0),
    (_S, -_S, 0.0),
    (0.0, 0.0, 1.0),
    (0.0, 0.0, 1.0),
)


def _geometry(n_what: str):
    inner = _vec3

    def check(key: str, value: Any) -> tuple:
        if not isinstance(value, (list, tuple)) or len(value) != 6:
            raise ValueError(f"{key}: expected 6 {n_what} (one per thruster M1..M6), got {value!r}")
        return tuple(inner(f"{key}[{i}]", v) for i, v in enumerate(value))

    return check


@dataclass(frozen=True)
class ThrusterParams(_FromDict):
    """Six Blue Robotics T200 thrusters on the standard (vectored) BlueROV2 frame.

    Attributes
    ----------
    battery_voltage_v : float
        Supply voltage (V); the T200 tables (12 V, 16 V) are interpolated linearly at it.
        14.8 V is the 4S battery of the paper's vehicle.
    time_constant_s : float
        First-order motor lag on thrust (s). 0.05 s is an assumption, not a measurement:
        a T200 (small BLDC motor with a light propeller) reaches speed in a few tens of
        ms, and ESC/propeller dynamics of this order are what ROV simulators commonly use.
        It is a parameter so a profile can change it; 0 disables the lag.
    positions_m : 6 x 3
        Thruster positions in the body frame (m), NED body axes.
    directions : 6 x 3
        Unit force directions for positive output, NED body axes (normalised on use).
    """

    battery_voltage_v: float = _checked(
        _scalar(lambda v: 12.0 <= v <= 16.0, "a voltage in [12, 16] V (the T200 tables' range)"),
        default=14.8,
    )
    time_constant_s: float = _checked(_nonneg, default=0.05)
    positions_m: tuple = _checked(_geometry("positions"), default=_DEFAULT_POSITIONS)
    directions: tuple = _checked(_geometry("directions"), default=_DEFAULT_DIRECTIONS)

    def _check_consistency(self, path: str) -> None:
        prefix = f"{path}." if path else ""
        for i, d in enumerate(self.directions):
            if math.sqrt(sum(c * c for c in d)) < 1e-6:
                raise ValueError(f"{prefix}directions[{i}]: expected a non-zero vector, got {d!r}")


# --- environment --------------------------------------------------------------------------

@dataclass(frozen=True)
class EnvParams(_FromDict):
    """Water, surface and current.

    Attributes
    ----------
    water_density_kg_m3 : float
        Fresh water (a pool) by default; 1025 for sea water.
    surface_pressure_pa : float
        Absolute pressure at the water surface (Pa).
    floor_depth_m : float or None
        Depth of a flat floor (m, +down); ``None`` for open water. The paper's pool is 1 m deep.
    current_ned_m_s : tuple of 3 floats
        Constant part of the water current, NED (m/s).
    current_gm_sigma_m_s : tuple of 3 floats
        Stationary standard deviation of the first-order Gauss-Markov part, per NED axis (m/s).
    current_gm_time_constant_s : float
        Correlation time of the Gauss-Markov part (s).
    """

    water_density_kg_m3: float = _checked(_positive, default=1000.0)
    surface_pressure_pa: float = _checked(_positive, default=101325.0)
    floor_depth_m: float | None = _checked(_optional(_positive), default=None)
    current_ned_m_s: tuple = _checked(_vec3, default=(0.0, 0.0, 0.0))
    current_gm_sigma_m_s: tuple = _checked(_vec3_nonneg, default=(0.0, 0.0, 0.0))
    current_gm_time_constant_s: float = _checked(_positive, default=30.0)


# --- sensors ------------------------------------------------------------------------------

@dataclass(frozen=True)
class SensorParams(_FromDict):
    """Bar30 pressure/depth sensor and BNO055-like IMU, as on the paper's vehicle.

    Attributes
    ----------
    depth_rate_hz : float
        Depth (pressure) sample rate (Hz); the paper reads the Bar30 at 10 Hz.
    depth_noise_sigma_m : float
        White noise on depth (m), applied before quantisation.
    depth_resolution_m : float
        Quantisation step of the reported depth (m); Bar30 (MS5837-30BA) ~0.2 mbar = 2 mm.
    imu_rate_hz : float
        Attitude and gyro sample rate (Hz); BNO055 at 100 Hz in the paper.
    attitude_noise_sigma_rad : float
        White noise on roll, pitch and yaw (rad).
    gyro_noise_sigma_rad_s : float
        White noise on p, q, r (rad/s).
    """

    depth_rate_hz: float = _checked(_positive, default=10.0)
    depth_noise_sigma_m: float = _checked(_nonneg, default=0.002)
    depth_resolution_m: float = _checked(_nonneg, default=0.002)
    imu_rate_hz: float = _checked(_positive, default=100.0)
    attitude_noise_sigma_rad: float = _checked(_nonneg, default=math.radians(0.1))
    gyro_noise_sigma_rad_s: float = _checked(_nonneg, default=math.radians(0.05))
