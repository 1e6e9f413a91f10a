"""``BlueROV2Sim``: the simulated vehicle the ArduSub side drives (the contract).

Frames and conventions are those of :mod:`sitl.rigid_body` (NED world, body x fwd /
y starboard / z down, eta = [x, y, z, phi, theta, psi], nu = [u, v, w, p, q, r], SI).

``step(dt)`` advances by as many fixed physics substeps (1 / physics_rate_hz) as fit in the
accumulated time and carries the remainder to the next call, so the physics is
independent of how the caller slices time. Each substep: the current and the motor lag
advance, the rigid body takes one RK4 step with the thrust (and any disturbance) held,
the surface/floor constraints apply, and sensors due at the new time are sampled.
``time_s`` is the physics time (a whole number of substeps), at most one substep behind
the sum of the ``dt`` passed in.
"""

from __future__ import annotations

import math

import numpy as np
import numpy.typing as npt

from sitl.environment import Environment
from sitl.params import EnvParams, SensorParams, ThrusterParams, VehicleParams, effective_vehicle
from sitl.rigid_body import RigidBody
from sitl.sensors import Sample, Sensors
from sitl.thrusters import ThrusterBank

__all__ = ["BlueROV2Sim", "Sample"]


class BlueROV2Sim:
    """A 6-DoF BlueROV2 (standard, 6 x T200) in water, with its depth sensor and IMU.

    Parameters
    ----------
    vehicle, thrusters, env, sensors : params or None
        Defaults from :mod:`sitl.params` when None.
    seed : int
        Seeds the current and the sensor noise; equal seeds give identical runs.
    initial_depth_m : float
        Starting depth (m, +down), at rest.
    initial_yaw_rad : float
        Starting heading (rad).
    physics_rate_hz : float
        Fixed RK4 rate (Hz), at least 200. The default is 200 Hz, not 400: the scalar RK4
        step costs about 20 us in CPython, so 400 Hz runs physics at only ~100x real time
        (``benchmarks/sim_speed.py``), while 200 Hz stays within ~1e-5 m / 3e-5 m/s of a
        1600 Hz reference over a 5 s manoeuvre (``tests/sitl/test_physics.py``).
    """

    def __init__(self, vehicle: VehicleParams | None = None, thrusters: ThrusterParams | None = None,
                 env: EnvParams | None = None, sensors: SensorParams | None = None,
                 seed: int = 0, initial_depth_m: float = 0.0, initial_yaw_rad: float = 0.0,
                 physics_rate_hz: float = 200.0) -> None:
        if not (isinstance(physics_rate_hz, (int, float)) and physics_rate_hz >= 200.0):
            raise ValueError(f"physics_rate_hz: expected a rate >= 200 Hz, got {physics_rate_hz!r}")
        self.vehicle_params = vehicle or VehicleParams()
        self.thruster_params = thrusters or ThrusterParams()
        self.env_params = env or EnvParams()
        self.sensor_params = sensors or SensorParams()
        self.physics_rate_hz = float(physics_rate_hz)
        self._h = 1.0 / self.physics_rate_hz
        # spawn keys are per child: adding the DVL's stream left the others' unchanged
        ss_env, ss_depth, ss_imu, ss_dvl = np.random.SeedSequence(seed).spawn(4)
        self.environment = Environment(self.env_params, np.random.default_rng(ss_env))
        self.thruster_bank = ThrusterBank(self.thruster_params)
        floor = self.env_params.floor_depth_m
        z0 = float(initial_depth_m)
        if floor is not None:
            z0 = min(z0, floor)
        self.body = RigidBody(
            effective_vehicle(self.vehicle_params),  # the plant-variation knobs folded in
            water_density_kg_m3=self.env_params.water_density_kg_m3,
            floor_depth_m=floor,
            eta=[0.0, 0.0, z0, 0.0, 0.0, float(initial_yaw_rad)],
        )
        self.body.eta[5] = math.atan2(math.sin(initial_yaw_rad), math.cos(initial_yaw_rad))
        self.sensors = Sensors(self.sensor_params, self.env_params,
                               np.random.default_rng(ss_depth), np.random.default_rng(ss_imu),
                               np.random.default_rng(ss_dvl))
        self._n_steps = 0
        self._pending_s = 0.0
        self._disturbances: list[tuple[float, list[float]]] = []  # (end time s, wrench)
        self.sensors.update(0.0, self.body.eta, self.body.nu)

    # --- commands ---------------------------------------------------------------------
    def set_pwm(self, pwm_us: npt.ArrayLike) -> None:
        """Command the six thrusters (us, motor order M1..M6), clamped to 1100..1900."""
        self.thruster_bank.set_pwm(pwm_us)

    def apply_disturbance(self, wrench_body_n: npt.ArrayLike, duration_s: float) -> None:
        """Add a constant body wrench (X, Y, Z in N; K, M, N in N m) for ``duration_s`` seconds.

        It acts on the physics substeps that start before ``time_s + duration_s``.
        """
        w = [float(x) for x in np.asarray(wrench_body_n, dtype=float).reshape(6)]
        if not duration_s > 0.0:
            raise ValueError(f"duration_s: expected a positive number, got {duration_s!r}")
        self._disturbances.append((self.time_s + float(duration_s), w))

    # --- time -------------------------------------------------------------------------
    def step(self, dt: float) -> None:
        """Advance physics and sensors by ``dt`` seconds (fixed substeps, remainder carried)."""
        if dt < 0.0:
            raise ValueError(f"dt: expected a non-negative time step, got {dt!r}")
        self._pending_s += dt
        h = self._h
        # the small tolerance keeps dt = k * h (in floating point) from losing a substep
        n = int(math.floor(self._pending_s / h + 1e-6))
        if n <= 0:
            return
        self._pending_s = max(0.0, self._pending_s - n * h)
        body, bank, env, sens = self.body, self.thruster_bank, self.environment, self.sensors
        for _ in range(n):
            t0 = self._n_steps * h
            env.advance(h)
            bank.advance(h)
            tau = bank.wrench()
            if self._disturbances:
                tau = self._add_disturbances(tau, t0)
            body.step(h, tau, env.current_ned_m_s())
            self._n_steps += 1
            sens.update(self._n_steps * h, body.eta, body.nu)

    def _add_disturbances(self, tau: list[float], t0: float) -> list[float]:
        active = [(end, w) for end, w in self._disturbances if t0 < end - 1e-12]
        self._disturbances = active
        for _, w in active:
            tau = [a + b for a, b in zip(tau, w, strict=True)]
        return tau

    # --- state (copies) ---------------------------------------------------------------
    @property
    def time_s(self) -> float:
        """Simulated time since construction (s)."""
        return self._n_steps * self._h

    @property
    def eta(self) -> np.ndarray:
        """NED pose x, y, z (m, z = depth, +down), phi, theta, psi (rad, in (-pi, pi]); a copy."""
        return np.array(self.body.eta)

    @property
    def nu(self) -> np.ndarray:
        """Body velocities u, v, w (m/s), p, q, r (rad/s); a copy."""
        return np.array(self.body.nu)

    @property
    def depth_m(self) -> float:
        """True depth (m, +down) = eta[2]; slightly negative when floating at the surface."""
        return self.body.eta[2]

    @property
    def pwm_us(self) -> np.ndarray:
        """Commanded PWM of M1..M6 (us), after clamping."""
        return self.thruster_bank.pwm_us.copy()

    @property
    def thrust_n(self) -> np.ndarray:
        """Actual (lagged) thrust of M1..M6 (N, + along each motor's positive direction)."""
        return self.thruster_bank.thrust_n

    @property
    def power_w(self) -> np.ndarray:
        """Electrical power drawn by M1..M6 (W)."""
        return self.thruster_bank.power_w

    @property
    def current_ned_m_s(self) -> np.ndarray:
        """Water current at the vehicle, NED (m/s)."""
        return np.array(self.environment.current_ned_m_s())
