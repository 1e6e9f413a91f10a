name: tuned-smcft-10hz
description: >-
  SMC-FT, t_b = 5 s, the paper's sensing: 10 Hz fixed loop, depth from the Bar30
  (SCALED_PRESSURE2) converting at 10 Hz, the paper's depth/heading sinusoids, roll at 0.

connection:
  url: sitl
  gcs_sysid: 255
  gcs_compid: 190
  vehicle_sysid: null
  heartbeat_timeout_s: 5.0

output:
  mode: manual_control
  max_thrust_fraction: 1.0

loop:
  rate_hz: 10
  trigger: fixed

controller:
  type: smcft
  t_b_s: 5.0
  axes: [z, roll, yaw]
  tau_limit: {z: 80, roll: 8, yaw: 20}
  smc:
    kappa: 5.0
    kd: {z: 60, roll: 1.0, yaw: 2.5}
    ki: {z: 0.7, roll: 0.05, yaw: 0.2}
    switching: sat
    boundary: {z: 0.2, roll: 0.05, yaw: 0.1}
  tbg:
    alpha0: 1.005
    delta: 0.001
    alpha_c: {z: 2.0, roll: 4.0, yaw: 2.0}

estimator:
  depth: kalman
  yaw_rate: gyro
  imu: scaled_imu2

differentiator:
  type: levant
  lambda1: 1.5
  lambda2: 1.1
  lipschitz: {z: 2.0, roll: 5.0, yaw: 2.0}
  init: first_sample
  lowpass_tau_s: 0.0

trajectory:
  z:    {type: sinusoid, offset: 0.50, amplitude: 0.25, period_s: 20, phase_deg: 0}
  yaw:  {type: sinusoid, offset_deg: 270, amplitude_deg: 30, period_s: 20, phase_deg: 0}
  roll: {type: constant, value_deg: 0}

mission:
  duration_s: 60
  arm: true
  disarm_at_end: true
  depth_source: scaled_pressure2

safety:
  heartbeat_timeout_s: 2.0
  depth_stale_s: 0.5
  attitude_stale_s: 0.5
  min_depth_m: -0.2
  max_depth_m: 0.95

logging:
  dir: runs
  tlog: true

sim:
  seed: 0
  initial_depth_m: 0.2
  initial_yaw_deg: 240
  battery_v: 14.8
  floor_depth_m: 1.0
  current_ned_mps: [0, 0, 0]
  current_sigma_mps: 0.0
  depth_noise_m: 0.001
  sensors: {depth_rate_hz: 10}
  vehicle: {}
