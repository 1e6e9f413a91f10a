# Tuned by gcs tune from profiles/paper-smcft-tb5.yaml (2026-12-16 05:11 UTC):
#   gcs tune profiles/paper-smcft-tb5.yaml --trials 40 --workers 2 --seed 0 --vary sim.vehicle.mass=x0.8,x1.2 --vary sim.vehicle.drag_scale=0.5,2 --vary sim.thrusters.thrust_scale=0.7,1.3 --set name=fair-smcft-10hz --out reports/tune-fair-smcft --quiet
# Budget: 40 trials x 8 runs (1 seed(s) x 8 plant variant(s): sim.vehicle.mass in x0.8, x1.2; sim.vehicle.drag_scale in 0.5, 2; sim.thrusters.thrust_scale in 0.7, 1.3); sampler tpe, --seed 0.
# Objective per run: depth_rmse_m / 0.02 + yaw_rmse_deg / 2 + 0.5 * u_rms; a run that trips safety, ends early, fails or limit-cycles scores 100; mean over the runs.
# Searched: smc.ki.z in [0.0005, 5] (log), smc.ki.yaw in [1e-05, 0.1] (log), smc.kd.z in [3.333, 3000] (log), smc.kd.yaw in [0.003333, 3] (log), tbg.alpha_c.z in [0.3333, 300] (log), tbg.alpha_c.yaw in [0.1667, 150] (log).
# Start (trial 0): objective 113.8611, depth RMSE 21.05 cm, heading RMSE 6.18 deg, u_rms 0.501, 8 of 8 runs worst.
# Tuned (trial 30): objective 4.4294, depth RMSE 5.38 cm, heading RMSE 3.38 deg, u_rms 0.097, 0 of 8 runs worst.
# Means over the tuning runs, in the embedded simulator as it ships.
name: fair-smcft-10hz
description: 'Paper experiment, SMC-FT with t_b = 5 s: z_d = 0.50 + 0.25 sin(wt) m,
  psi_d = 270 + 30 sin(wt) deg, roll_d = 0, T = 20 s, 10 Hz loop, 60 s, Bar30 depth,
  Levant differentiator, pool floor at 1.0 m.'
connection: {url: sitl, gcs_sysid: 255, gcs_compid: 190, heartbeat_timeout_s: 5.0}
output: {mode: manual_control, max_thrust_fraction: 1.0, battery_v: 14.8}
loop: {rate_hz: 10.0, trigger: fixed}
mission: {duration_s: 60.0, arm: true, disarm_at_end: true, depth_source: scaled_pressure2,
  ready_timeout_s: 30.0}
controller:
  type: smcft
  axes: [z, roll, yaw]
  t_b_s: 5.0
  tau_limit: {x: .inf, y: .inf, z: 80.0, roll: 10.0, pitch: .inf, yaw: 10.0}
  smc:
    ki: {z: 0.0043120268083818485, roll: 0.005, yaw: 0.0017457053335462615}
    kd: {z: 15.732155317221874, roll: 0.1, yaw: 0.19000537862331562}
    kappa: 5.0
    switching: sign
  tbg:
    alpha0: 1.005
    delta: 0.001
    alpha_c: {z: 1.8503324716949663, roll: 10.0, yaw: 4.999274620759635}
differentiator: {type: levant, lambda1: 1.5, lambda2: 1.1, lipschitz: 1.0, init: first_sample,
  lowpass_tau_s: 0.0}
estimator: {depth: differentiator, yaw_rate: differentiator, imu: scaled_imu2, accel_noise: 0.5,
  accel_noise_no_imu: 10.0, bias_walk: 0.0, depth_noise_m: 0.003}
trajectory:
  z: {type: sinusoid, offset: 0.5, amplitude: 0.25, period_s: 20.0, phase_deg: 0.0}
  roll: {type: constant, value_deg: 0.0}
  yaw: {type: sinusoid, offset_deg: 270.0, amplitude_deg: 30.0, period_s: 20.0, phase_deg: 0.0}
safety: {heartbeat_timeout_s: 2.0, depth_stale_s: 0.5, attitude_stale_s: 0.5, depth_frozen_s: 3.0,
  max_latency_s: 0.15, min_depth_m: -0.2, max_depth_m: 0.95}
logging: {dir: runs, tlog: true}
sim:
  seed: 0
  initial_depth_m: 0.2
  initial_yaw_deg: 240.0
  battery_v: 14.8
  floor_depth_m: 1.0
  current_ned_mps: [0.0, 0.0, 0.0]
  current_sigma_mps: 0.0
  depth_noise_m: 0.001
  vehicle:
    mass: 11.5
    weight_n: 112.8
    buoyancy_n: 114.8
    buoyancy_ref_density_kg_m3: 1000.0
    r_g_m: [0.0, 0.0, 0.02]
    r_b_m: [0.0, 0.0, 0.0]
    inertia_kg_m2: [0.16, 0.16, 0.16]
    added_mass: [-5.5, -12.7, -14.57, -0.12, -0.12, -0.12]
    linear_damping: [-4.03, -6.22, -5.18, -0.07, -0.07, -0.07]
    quadratic_damping: [-18.18, -21.66, -36.99, -1.55, -1.55, -1.55]
    added_mass_coriolis_scale: 1.0
    height_m: 0.25
    inertia_scale: 1.0
    added_mass_scale: 1.0
    drag_scale: 1.0
    buoyancy_offset_n: 0.0
  sensors: {depth_rate_hz: 10.0, pressure_resolution_pa: 10.0, ekf_depth_time_constant_s: 0.5,
    imu_rate_hz: 100.0, attitude_noise_sigma_deg: 0.1, yaw_noise_sigma_deg: 0.1, yaw_bias_sigma_deg: 0.3,
    yaw_bias_time_constant_s: 60.0, gyro_noise_sigma_rad_s: 0.0008726646259971648,
    gyro_bias_sigma_rad_s: 0.0008726646259971648, accel_noise_sigma_m_s2: 0.02, accel_bias_sigma_m_s2: 0.03,
    dvl_rate_hz: 8.0, dvl_noise_sigma_m_s: 0.005, dvl_dropout_prob: 0.02, delay_s: 0.0}
  thrusters:
    time_constant_s: 0.05
    thrust_scale: 1.0
    efficiency: [1.0, 1.0, 1.0, 1.0, 1.0, 1.0]
    positions_m:
    - [0.14, 0.092, 0.0]
    - [0.14, -0.092, 0.0]
    - [-0.15, 0.092, 0.0]
    - [-0.15, -0.092, 0.0]
    - [0.0, 0.109, -0.077]
    - [0.0, -0.109, -0.077]
    directions:
    - [-0.7071067811865476, 0.7071067811865476, 0.0]
    - [-0.7071067811865476, -0.7071067811865476, 0.0]
    - [0.7071067811865476, 0.7071067811865476, 0.0]
    - [0.7071067811865476, -0.7071067811865476, 0.0]
    - [0.0, 0.0, 1.0]
    - [0.0, 0.0, 1.0]
  positioning: false
  boot_elapsed_s: 0.0
