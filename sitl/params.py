"""Parameters of the simulated BlueROV2, its thrusters, its environment and its sensors.

All values are SI (m, kg, s, N, N·m, Pa, rad). Frames: NED world frame; body frame x forward,
y starboard, z down (Fossen 2011), origin at the centre of buoyancy (CO = CB).

Every class is a frozen pydantic dataclass, so construction validates: unknown keys and bad
values raise naming the key and what was expected. The profile's ``sim`` section is checked
by these same types (``gcs.profile``). Their value types, error and base are
:mod:`sitl.param_types`; :meth:`~sitl.param_types.Params.from_dict` turns the first error into
``ValueError("sim.vehicle.mass: expected a positive number, got -3")``.
"""

from __future__ import annotations

import dataclasses
import math
from typing import Annotated, Self

from pydantic import ConfigDict, model_validator
from pydantic.dataclasses import dataclass

from sitl.param_types import (
    BatteryVoltage,
    Count,
    Fraction,
    NonNegative,
    NonPositive,
    Number,
    Params,
    Positive,
    PositiveOrNone,
    expected,
    sequence,
)

__all__ = [
    "VehicleParams", "effective_vehicle", "ThrusterParams", "EnvParams", "SensorParams", "GRAVITY_M_S2",
    "Positive", "NonNegative", "Vec3", "BatteryVoltage", "PositiveOrNone",
]

#: Standard gravity (m/s^2), used for pressure and to turn W, B into masses where needed.
GRAVITY_M_S2 = 9.81

_CONFIG = ConfigDict(extra="forbid")


_Vec3NonNeg = Annotated[tuple[NonNegative, NonNegative, NonNegative], sequence(3, "a sequence of 3 numbers")]
_Vec3Pos = Annotated[tuple[Positive, Positive, Positive], sequence(3, "a sequence of 3 numbers")]
Vec3 = Annotated[tuple[Number, Number, Number], sequence(3, "a sequence of 3 numbers")]
_Vec6NonPos = Annotated[tuple[NonPositive, NonPositive, NonPositive, NonPositive, NonPositive, NonPositive],
                        sequence(6, "a sequence of 6 numbers")]
_Vec6NonNeg = Annotated[tuple[NonNegative, NonNegative, NonNegative, NonNegative, NonNegative, NonNegative],
                        sequence(6, "a sequence of 6 numbers")]
_Six3 = tuple[Vec3, Vec3, Vec3, Vec3, Vec3, Vec3]
_Geometry = Annotated[_Six3, sequence(6, "6 positions (one per thruster M1..M6)")]
_Directions = Annotated[_Six3, sequence(6, "6 directions (one per thruster M1..M6)")]


# --- vehicle ------------------------------------------------------------------------------

@dataclass(frozen=True, config=_CONFIG)
class VehicleParams(Params):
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
        X_u|u|, Y_v|v|, Z_w|w|, K_p|p|, M_q|q|, N_r|r| (N s^2/m^2, N m s^2/rad^2). Wu's
        except X_u|u|: with the T200 tables' full forward thrust (118 N at 14.8 V) Wu's -18.18
        balances at 2.5 m/s, not at Blue Robotics' rated 1.5 m/s; -49.8 does, lumping the
        static tables' missing thrust loss at speed; Y_v|v| keeps Wu's ratio to it (-59.3).
    added_mass_coriolis_scale : float
        Factor in [0, 1] on the added-mass Coriolis-centripetal term C_A(nu_r) nu_r (Fossen).
    roll_pitch_munk_scale : float
        Factor in [0, 1] on the roll and pitch Munk pairs of C_A, the entries (4,2) (4,3)
        (5,1) (5,3) and their transposes: the terms (Z_wdot - X_udot) u w in pitch and
        (Y_vdot - Z_wdot) v w in roll of C_A nu, with the forces that keep C_A
        skew-symmetric (energy is conserved at any value). 0, as Fossen's MSS ``remus100.m`` does for pitch and
        yaw: these potential-flow moments need attached flow, and on the open, bluff frame
        the moment of the separated cross-flow drag is nil about the CB of a fore-aft
        symmetric body (Wu's diagonal D is that drag). At 1 (the full C_A) the pitch moment
        beats z_g W above u = sqrt(z_g W / (X_udot - Z_wdot)) ~ 0.5 m/s and the vehicle
        tumbles. Exactly zero when u = v = 0 and p = q = 0 (pure heave and yaw).
        docs/hydrodynamics.md has the argument and the sources.
    yaw_munk_scale : float
        The same for the yaw Munk pair, (Y_vdot - X_udot) u v: 0 on the same argument (and
        ``remus100.m``); at 1 a full sway stick at 1.5 m/s surge yawed the held vehicle 11 deg.
    height_m : float
        Vertical extent used for the surface model: buoyancy falls linearly to zero as the
        vehicle emerges over this height (so at rest it floats at z = -h (1 - W/B) ~ -4 mm).

    Plant-variation knobs (a plant unlike the model; 1 / 0 = the nominal set above). Each
    could be written into the fields above; these scale them so a robustness sweep changes
    one number. :func:`effective_vehicle` folds them in.

    inertia_scale : float
        Factor on mass and ``inertia_kg_m2`` (rigid-body inertia; weight unchanged).
    added_mass_scale : float
        Factor on ``added_mass``.
    drag_scale : float
        Factor on ``linear_damping`` and ``quadratic_damping``.
    buoyancy_offset_n : float
        Added to ``buoyancy_n`` (N): > 0 more positively buoyant (e.g. +5 N of foam).
    """

    mass: Positive = 11.5
    weight_n: NonNegative = 112.8
    buoyancy_n: NonNegative = 114.8
    buoyancy_ref_density_kg_m3: Positive = 1000.0
    r_g_m: Vec3 = (0.0, 0.0, 0.02)
    r_b_m: Vec3 = (0.0, 0.0, 0.0)
    inertia_kg_m2: _Vec3Pos = (0.16, 0.16, 0.16)
    added_mass: _Vec6NonPos = (-5.5, -12.7, -14.57, -0.12, -0.12, -0.12)
    linear_damping: _Vec6NonPos = (-4.03, -6.22, -5.18, -0.07, -0.07, -0.07)
    quadratic_damping: _Vec6NonPos = (-49.8, -59.3, -36.99, -1.55, -1.55, -1.55)
    added_mass_coriolis_scale: Fraction = 1.0
    roll_pitch_munk_scale: Fraction = 0.0
    yaw_munk_scale: Fraction = 0.0
    height_m: Positive = 0.25
    inertia_scale: Positive = 1.0
    added_mass_scale: NonNegative = 1.0
    drag_scale: NonNegative = 1.0
    buoyancy_offset_n: Number = 0.0


def _scaled6(v: tuple[float, float, float, float, float, float], k: float
             ) -> tuple[float, float, float, float, float, float]:
    return (k * v[0], k * v[1], k * v[2], k * v[3], k * v[4], k * v[5])


def effective_vehicle(vp: VehicleParams) -> VehicleParams:
    """``vp`` with its plant-variation knobs folded into the physical fields (knobs reset)."""
    if (vp.inertia_scale, vp.added_mass_scale, vp.drag_scale, vp.buoyancy_offset_n) == (1.0, 1.0, 1.0, 0.0):
        return vp
    ki, ka, kd = vp.inertia_scale, vp.added_mass_scale, vp.drag_scale
    ix, iy, iz = vp.inertia_kg_m2
    return dataclasses.replace(
        vp, mass=vp.mass * ki, inertia_kg_m2=(ki * ix, ki * iy, ki * iz),
        added_mass=_scaled6(vp.added_mass, ka), linear_damping=_scaled6(vp.linear_damping, kd),
        quadratic_damping=_scaled6(vp.quadratic_damping, kd),
        buoyancy_n=max(0.0, vp.buoyancy_n + vp.buoyancy_offset_n),
        inertia_scale=1.0, added_mass_scale=1.0, drag_scale=1.0, buoyancy_offset_n=0.0)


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


@dataclass(frozen=True, config=_CONFIG)
class ThrusterParams(Params):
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
    thrust_scale : float
        Factor on every thruster's thrust per command (plant variation: a plant with more or
        less thrust per command than the T200 tables; power is left at the table's).
    efficiency : 6 floats
        Per-thruster factor on thrust (M1..M6), e.g. 0.5 for a fouled or damaged propeller.

    ``battery_voltage_v`` is the battery the thrusters really see; what an app assumes is
    the app's own setting, so the two can differ (a 12 V pack the app is not told about).
    """

    battery_voltage_v: BatteryVoltage = 14.8
    time_constant_s: NonNegative = 0.05
    thrust_scale: NonNegative = 1.0
    efficiency: _Vec6NonNeg = (1.0, 1.0, 1.0, 1.0, 1.0, 1.0)
    positions_m: _Geometry = _DEFAULT_POSITIONS
    directions: _Directions = _DEFAULT_DIRECTIONS

    @model_validator(mode="after")
    def _directions_nonzero(self) -> Self:
        for i, d in enumerate(self.directions):
            if math.sqrt(sum(c * c for c in d)) < 1e-6:
                raise expected("a non-zero vector", d, ("directions", i))
        return self


# --- environment --------------------------------------------------------------------------

@dataclass(frozen=True, config=_CONFIG)
class EnvParams(Params):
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

    water_density_kg_m3: Positive = 1000.0
    surface_pressure_pa: Positive = 101325.0
    floor_depth_m: PositiveOrNone = None
    current_ned_m_s: Vec3 = (0.0, 0.0, 0.0)
    current_gm_sigma_m_s: _Vec3NonNeg = (0.0, 0.0, 0.0)
    current_gm_time_constant_s: Positive = 30.0


# --- sensors ------------------------------------------------------------------------------

@dataclass(frozen=True, config=_CONFIG)
class SensorParams(Params):
    """The stock BlueROV2's sensors as ArduSub reports them (docs/sensor-models.md has the
    measurements). "SITL tlogs" = ArduSub 4.7 SITL flying this project's physics (the
    firmware-json-2026-12-16 runs): figures of the firmware's estimator and its simulated
    sensors, not of real hardware; "assumption" = not measured.

    Bar30 (MS5837-30BA, SCALED_PRESSURE2): ``depth_rate_hz`` conversions per second
    (ArduPilot's AP_Baro_MS56XX runs a 100 Hz timer that converts temperature once and
    pressure four times per cycle: 80 Hz; the paper read it at 10 Hz), accumulated by the
    driver; ``depth_publish_rate_hz`` times a second the frontend takes the mean of the
    conversions accumulated since its last call (ArduSub calls ``barometer.update()`` only
    from ``Sub::update_altitude``, scheduled at 10 Hz: ArduSub/Sub.cpp, ArduSub/sensors.cpp;
    AP_Baro_MS5611.cpp ``update()`` averages and clears the accumulator), and that mean is
    what SCALED_PRESSURE2 carries, repeated when streamed faster. A conversion rate at or
    below the publication rate publishes each conversion once (none new: the last value
    stays, as the driver's ``update()`` returns on an empty accumulator). ``depth_noise_sigma_m``
    white noise of one conversion (m of water, 2 mm ~ 0.2 mbar, assumption of the order of
    the datasheet's resolution; a published mean of n conversions has 1/sqrt(n) of it);
    ``pressure_resolution_pa`` quantisation of each conversion (10 Pa: the driver "only
    reports to 0.1 mbar"; 20 Pa = the 0.2 mbar datasheet resolution).

    Bar30 faults (for the in-flight sensor monitor's tests; each off while its ``*_from_s``
    is null, times in simulated s): from ``depth_noisy_from_s`` each conversion's noise is
    ``depth_noisy_sigma_m`` instead; from ``depth_frozen_from_s`` every publication repeats
    the last value; from ``depth_offset_from_s`` ``depth_offset_m`` is added to the depth
    published; from ``depth_spike_from_s`` each publication carries, with probability
    ``depth_spike_rate_hz / depth_publish_rate_hz``, a spike of ``depth_spike_size_m`` of a
    random sign, at most ``depth_spike_count`` of them (0: no limit). The spikes have a
    random stream of their own (spawned from the depth noise's seed), so the noise is the
    same with and without them.

    EKF depth (GLOBAL_POSITION_INT.relative_alt, LOCAL_POSITION_NED.z, ALT_HOLD): a
    complementary filter, the EKF's vertical velocity (the truth, delayed like the sensors)
    integrated and pulled to the Bar30 depth with ``ekf_depth_time_constant_s`` (0.5 s,
    assumption). SITL tlogs: relative_alt does not lag the barometer (it leads
    SCALED_PRESSURE by 0.08-0.13 s, the IMU-propagated output), white residual 1.33-1.43 cm
    against it (the SITL barometer's noise), 0.33-0.42 mm of high-frequency noise of its own
    at 50 Hz while holding (1.6-2.0 mm in the early-* runs, moving more).

    AHRS (ATTITUDE, AHRS2, headings): white noise ``attitude_noise_sigma_rad`` on roll and
    pitch, ``yaw_noise_sigma_rad`` on yaw, 0.1 deg each (assumption, kept from before: the
    SITL tlogs show less, <= 0.01 and 0.045 deg per 100 Hz sample, but that is ArduPilot
    SITL's simulated IMU, not a real one, so the larger figure stays); a first-order
    Gauss-Markov yaw bias of stationary sigma ``yaw_bias_sigma_rad`` and correlation time
    ``yaw_bias_time_constant_s`` (compass error, assumption). The boot phases (DCM,
    unaligned EKF) are :mod:`sitl.ardusub.boot`'s.

    IMU (RAW_IMU, SCALED_IMU2, ATTITUDE rates) at ``imu_rate_hz``: gyro white noise
    ``gyro_noise_sigma_rad_s`` and constant bias of sigma ``gyro_bias_sigma_rad_s``;
    accelerometer (specific force incl. gravity) white noise ``accel_noise_sigma_m_s2`` and
    constant bias of sigma ``accel_bias_sigma_m_s2`` (both assumptions of the order of an
    ICM-20602/BNO055-class MEMS IMU; biases drawn once per seed).

    DVL (only with positioning; Water Linked DVL A50 datasheet figures from memory, so
    assumptions): velocity at ``dvl_rate_hz`` (the A50 gives 2-15 Hz with altitude), white
    noise ``dvl_noise_sigma_m_s`` per axis, each ping lost with ``dvl_dropout_prob``.

    ``delay_s``: extra delay on every sensor the vehicle reports (s; plant variation).
    """

    depth_rate_hz: Positive = 80.0
    depth_publish_rate_hz: Positive = 10.0
    depth_noise_sigma_m: NonNegative = 0.002
    depth_noisy_from_s: PositiveOrNone = None
    depth_noisy_sigma_m: NonNegative = 0.2
    depth_frozen_from_s: PositiveOrNone = None
    depth_offset_from_s: PositiveOrNone = None
    depth_offset_m: Number = 0.1
    depth_spike_from_s: PositiveOrNone = None
    depth_spike_rate_hz: Positive = 1.0
    depth_spike_size_m: Number = 0.3
    depth_spike_count: Count = 0
    pressure_resolution_pa: NonNegative = 10.0
    ekf_depth_time_constant_s: Positive = 0.5
    imu_rate_hz: Positive = 100.0
    attitude_noise_sigma_rad: NonNegative = math.radians(0.1)
    yaw_noise_sigma_rad: NonNegative = math.radians(0.1)
    yaw_bias_sigma_rad: NonNegative = math.radians(0.3)
    yaw_bias_time_constant_s: Positive = 60.0
    gyro_noise_sigma_rad_s: NonNegative = math.radians(0.05)
    gyro_bias_sigma_rad_s: NonNegative = math.radians(0.05)
    accel_noise_sigma_m_s2: NonNegative = 0.02
    accel_bias_sigma_m_s2: NonNegative = 0.03
    dvl_rate_hz: Positive = 8.0
    dvl_noise_sigma_m_s: NonNegative = 0.005
    dvl_dropout_prob: Fraction = 0.02
    delay_s: NonNegative = 0.0
