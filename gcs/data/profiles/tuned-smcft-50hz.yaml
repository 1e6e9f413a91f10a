# A tuned SMC-FT at 50 Hz: the paper's law (section 3.4.3) with gains chosen for this
# vehicle in SI units rather than the paper's numbers, and a boundary layer against
# chattering. All values are SI; keys ending in _deg are degrees.
#
# Tuned in the embedded simulator (gcs dry-run, seed 0): depth RMSE ~0.4 cm and heading
# RMSE ~0.3 deg after t_b, both inside their bands (2 cm, 2 deg) from ~4 s on.
# Depth comes from LOCAL_POSITION_NED.z: ArduSub's EKF depth (Bar30 fused with the IMU),
# streamed at 50 Hz. The raw Bar30 at 10 Hz (SCALED_PRESSURE2) cannot carry a loop this
# stiff: with it the same gains limit-cycle (~25 cm); in the simulator that message's
# z is the truth, standing in for the EKF.

name: tuned-smcft-50hz
description: >-
  SMC-FT, t_b = 5 s, 50 Hz loop, SI-tuned gains (first guess, to be tuned in the
  simulator): the paper's depth/heading sinusoids, roll held at 0.

connection:
  url: sitl                    # in-process simulator; a real vehicle: udpin:0.0.0.0:14550
  gcs_sysid: 255               # our MAVLink system id (1..255)
  gcs_compid: 190              # our component id (0..255)
  vehicle_sysid: null          # null = the first submarine heartbeat seen
  heartbeat_timeout_s: 5.0     # wait this long for the first heartbeat

output:
  mode: manual_control         # MANUAL_CONTROL messages (or rc_override)
  max_thrust_fraction: 1.0     # scale on every axis command, (0, 1]

loop:
  rate_hz: 50                  # 5x the paper's loop; the link carries up to 100 Hz

controller:
  type: smcft
  t_b_s: 5.0                   # predefined convergence time after the controller starts, s
  axes: [z, roll, yaw]         # driven DOF; x, y and pitch get zero demand
  tau_limit: {z: 80, roll: 8, yaw: 20}   # N / N·m: about what the T200s give at 14.8 V
  smc:
    kappa: 5.0                 # S_d decay, 1/s
    # K_d sets how hard S is pushed to 0: with mass m, S decays roughly as exp(-K_d t / m),
    # so K_d / m ~ 4-10 1/s (time constant 0.1-0.25 s, several loop periods at 50 Hz).
    kd: {z: 150, roll: 2.0, yaw: 2.5}       # N s/m, N·m s/rad
    ki: {z: 0.5, roll: 0.05, yaw: 0.05}     # integral of sign(S_eta): rejects buoyancy/bias
    switching: sat             # boundary layer instead of sign() against chattering...
    boundary: {z: 0.02, roll: 0.05, yaw: 0.05}   # ...of this width in S units (m/s, rad/s)
  tbg:
    alpha0: 1.005              # 1 + eps, as in the paper
    delta: 0.001               # 0 < delta << 1: e(t_b) = e(t0) (delta/(1+delta))^alpha0
    alpha_c: {z: 2.0, roll: 4.0, yaw: 2.0}  # slope after t_b, 1/s: below K_d/m so S stays
                                            # the fast loop and e the slow one

differentiator:
  type: levant
  lambda1: 1.5
  lambda2: 1.1                 # (scaled by L^(1/2) and L per axis, NOTES 9)
  lipschitz: {z: 2.0, roll: 5.0, yaw: 2.0}   # bound on |f''|: m/s^2, rad/s^2
  init: first_sample
  lowpass_tau_s: 0.0           # Euler only

trajectory:
  # z_d = 0.50 + 0.25 sin(2 pi t / 20) m; psi_d = 270 + 30 sin(2 pi t / 20) deg
  z:    {type: sinusoid, offset: 0.50, amplitude: 0.25, period_s: 20, phase_deg: 0}
  yaw:  {type: sinusoid, offset_deg: 270, amplitude_deg: 30, period_s: 20, phase_deg: 0}  # heading
  roll: {type: constant, value_deg: 0}

mission:
  duration_s: 60
  arm: true
  disarm_at_end: true
  depth_source: local_position_ned         # ArduSub's EKF depth at 50 Hz (see the top)

safety:
  heartbeat_timeout_s: 2.0
  depth_stale_s: 0.5           # the Bar30 gives a new depth at ~10 Hz even at a 50 Hz loop
  attitude_stale_s: 0.2        # the IMU streams much faster than depth
  min_depth_m: -0.2
  max_depth_m: 0.95            # just above the 1.0 m pool floor

logging:
  dir: runs
  tlog: true

sim:
  seed: 0
  initial_depth_m: 0.2         # start away from the reference
  initial_yaw_deg: 240
  battery_v: 14.8
  floor_depth_m: 1.0
  current_ned_mps: [0, 0, 0]
  current_sigma_mps: 0.0
  depth_noise_m: 0.001
  vehicle: {}
