# Three BlueROV2s that cannot talk to each other, started at one common t0 with one t_b:
# each SMC-FT converges at t_b whatever its own initial error, so they reach their
# trajectories at the same moment (the paper's motivation, section 1).
# Run: gcs fleet profiles/fleet-3-smcft.yaml      (embedded simulator, three vehicles)
# Against real vehicles: give each member its own connection.url and vehicle_sysid.
name: fleet-3-smcft
description: Three vehicles, different initial depth and heading errors, one t_b.

connection: {url: sitl}
# Sensing as in tuned-smcft-50hz.yaml, what a stock BlueROV2 sends (no LOCAL_POSITION_NED):
# Bar30 depth fused with the IMU in the Kalman filter, gyro heading rate, a step per ATTITUDE.
loop: {rate_hz: 50, trigger: sample}
controller:
  type: smcft
  t_b_s: 8.0
  axes: [z, roll, yaw]
  tau_limit: {z: 80, roll: 8, yaw: 20}
  smc:
    kappa: 5.0
    # the tuned 50 Hz profile's gains and depth layer (see there why): with this sensing the
    # old ki {z 0.5, yaw 0.05}, boundary.z 0.02 left 1.2-1.3 cm depth error after t_b (a
    # limit cycle against the estimate's lag), these 0.3-0.4 cm (seeds 1-3); kd.yaw 2.5 as
    # there (5.0 limit-cycles at 2.3 Hz with 50 ms more sensor delay)
    kd: {z: 150, roll: 2.0, yaw: 2.5}
    ki: {z: 0.25, roll: 0.05, yaw: 0.2}
    switching: sat
    boundary: {z: 0.1, roll: 0.05, yaw: 0.05}
  tbg: {alpha0: 1.005, delta: 0.001, alpha_c: {z: 2.0, roll: 4.0, yaw: 2.0}}
estimator: {depth: kalman, imu: scaled_imu2, bias_walk: 0.01, yaw_rate: gyro}
differentiator:              # roll's rate
  type: levant
  lipschitz: {z: 2.0, roll: 5.0, yaw: 2.0}
trajectory:
  z:    {type: sinusoid, offset: 0.50, amplitude: 0.25, period_s: 20}
  yaw:  {type: sinusoid, offset_deg: 270, amplitude_deg: 30, period_s: 20}
  roll: {type: constant, value_deg: 0}
mission:
  duration_s: 20
  depth_source: scaled_pressure2     # the Bar30 (see tuned-smcft-50hz.yaml)
safety: {min_depth_m: -0.2, max_depth_m: 0.95}
sim: {floor_depth_m: 1.0}

fleet:                       # one entry per vehicle: what differs from the profile above
  - sim: {initial_depth_m: 0.1, initial_yaw_deg: 230, seed: 1}
  - sim: {initial_depth_m: 0.9, initial_yaw_deg: 300, seed: 2}
  - sim: {initial_depth_m: 0.85, initial_yaw_deg: 320, seed: 3}
