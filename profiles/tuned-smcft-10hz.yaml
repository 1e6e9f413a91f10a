# A tuned SMC-FT on the paper's own sensing: a 10 Hz fixed-rate loop and the Bar30 read
# through SCALED_PRESSURE2, converting at 10 Hz (paper section 4), with the paper's
# trajectory and t_b = 5 s. The law is the paper's (section 3.4.3); the gains are chosen
# for this vehicle in SI units, not the paper's numbers. All values are SI; keys ending
# in _deg are degrees. Everything here is what a stock BlueROV2 sends: no
# LOCAL_POSITION_NED (no DVL), depth from the Bar30, attitude, gyro and accelerometer.
#
# Tuned in the embedded (stock) simulator as it ships, fresh boot, seeds 0-2, on the
# app's own signals (never the simulator's truth): depth RMSE 0.21 / 0.21 / 0.21 cm and
# heading RMSE 0.15 / 0.15 / 0.14 deg after t_b (MANUAL_CONTROL), the predefined-time
# property holding (error at t_b/2 at 54-58 % of its
# start, inside 2 cm / 2 deg from t_b on). The paper reports 1.03 cm / 2.72 deg in its
# pool with this sensing. Print the figures with
#   gcs dry-run profiles/tuned-smcft-10hz.yaml --seed N --out runs --quiet
# and the plant-variation table (thrust x0.6/x1.5, inertia +-30 %, drag x0.5/x2,
# buoyancy +-5 N, +50 ms sensor delay, a 12 V battery) with benchmarks/plant_variation.py:
# no limit cycle anywhere, depth RMSE within 1.7x nominal except thrust x0.6 (0.74 cm,
# 3.5x, out of its band after t_b; 0.78 cm before the firmware retune below, so since the
# depth K_d 60 -> 45), and drag x2 out of band after t_b on 2 seeds of 3 (0.35 cm).
# Large heading errors: the torque is not the limit at 10 Hz (a 90 deg turn by t_b needs
# ~0.6 N·m of 20, benchmarks/tb_feasibility.py), the loop's tracking is: from 90 and 95 deg
# the heading is inside 2 deg by t_b (4.1 / 4.6 s), from 100 deg at 5.5 s, from 120 deg
# at 6.2 s with 4.5 deg after t_b, all without a limit cycle. More heading K_i or K_d
# reaches further but cycles with 50 ms more sensor delay.
#
# On the real ArduSub firmware (SITL on this project's physics, benchmarks/firmware_gap.py,
# issue 21) this profile limit-cycled at 0.6 Hz (3.3-4.5 cm): the loop predicted with one
# IMU sample per period and could not make up the Bar30 value's 0-100 ms age there. The
# fixed loop now fuses every IMU sample as it arrives (0.83 cm); the depth K_d 60 -> 45,
# alpha_c 2 -> 1.2 and depth_noise_m 0.003 -> 0.005 leave phase margin for the firmware's
# 10-20 ms more input latency (0.50 cm there, inside 2 cm from 4.4 s). That still left a
# 0.55-0.78 Hz depth oscillation (~0.5 cm rms) on the firmware, the same with roll not
# flown, a slower integral (ki.z 0.2: 0.75 cm, 4.5 cm after t_b) or a wider boundary
# (0.5: 0.76 cm); the depth alpha_c 1.2 -> 0.7 (a slower surface after t_b, further from
# the S loop) took it under the limit-cycle line: 0.48 cm (0.5: 0.50), against 0.21 cm
# here in the simulator (was 0.18).
#
# What makes 10 Hz work (issue 12 measured the 50 Hz profile's gains on this sensing:
# a limit cycle, 13-15 cm / 7 deg):
# - estimator.depth: kalman. The Bar30 gives a new depth every 0.1 s; the filter predicts
#   with the IMU's vertical specific force between readings and accounts for the reading's
#   delay, so depth and heave rate come with little lag. The paper's Levant/Euler
#   differentiators on a 10 Hz depth give a rate that lags by about a loop period:
#   with this profile's gains and `estimator.depth: differentiator` depth RMSE is 2.4-3.1 cm
#   (seeds 0-1), out of the 2 cm band.
# - estimator.yaw_rate: gyro. The heading rate is the gyro's (ATTITUDE's body rates),
#   not a derivative of a 10 Hz heading, so it has neither the differentiator's lag nor
#   its noise gain. The Levant differentiator (below) still gives the roll rate.
# - wide boundary layers: at 10 Hz a thin boundary makes the integral of sign(S) a relay
#   that, with a loop period of delay, cycles the depth at ~1 Hz (boundary 0.02 m/s:
#   tau_z swinging +-10 N, 1.15 cm RMSE, out of the 2 cm band). With 0.2 m/s the integral
#   acts linearly (ki/boundary = 3.5 1/s), which ends the cycle.
# - K_d below the 50 Hz profile's: the loop period plus the sensors' delay leave less
#   phase margin, so S is pushed to zero about as fast as the loop still sees it.

name: tuned-smcft-10hz         # run directories and logs are named after this
description: >-
  SMC-FT, t_b = 5 s, the paper's sensing: 10 Hz fixed loop, depth from the Bar30
  (SCALED_PRESSURE2) converting at 10 Hz, Kalman depth with the IMU, gyro heading rate;
  z_d = 0.50 + 0.25 sin(wt) m, psi_d = 270 + 30 sin(wt) deg, roll_d = 0, T = 20 s, 60 s.

connection:
  url: sitl                    # in-process simulator; a real vehicle: udpin:0.0.0.0:14550
  gcs_sysid: 255               # our MAVLink system id (1..255)
  gcs_compid: 190              # our component id (0..255)
  vehicle_sysid: null          # null = the first submarine heartbeat seen
  heartbeat_timeout_s: 5.0     # wait this long for the first heartbeat

output:
  mode: manual_control         # MANUAL_CONTROL messages; rc_override holds the same figures
  max_thrust_fraction: 1.0     # scale on every axis command, (0, 1]
  battery_v: 14.8              # the T200 curve's voltage when the vehicle reports none
                               # (a 4S pack); otherwise it follows SYS_STATUS (thrust_voltage)

loop:
  rate_hz: 10                  # the paper's hardware limited its control loop to 10 Hz
  trigger: fixed               # the paper's fixed schedule (sample: a step per ATTITUDE)

controller:
  type: smcft
  t_b_s: 5.0                   # predefined convergence time after the controller starts, s
  axes: [z, roll, yaw]         # driven DOF; x, y and pitch get zero demand
  tau_limit: {z: 80, roll: 8, yaw: 20}   # N / N·m: about what the T200s give at 14.8 V
  smc:
    kappa: 5.0                 # S_d decay, 1/s (the paper's)
    # tau = -K_d (S + K_i * integral of sat(S / boundary)). K_d / m is the rate at which S
    # is pushed to 0 (depth: 45 N s/m on 11.5 kg + 14.6 kg added mass ~ 1.7 1/s); heading 2.5
    # and roll 0.5 N·m s/rad. Higher heading K_d (3-4) tracks better on the model but
    # cycles at ~1.5 Hz with 50 ms more sensor delay; roll 1-2 cycles at 2-5 deg: at 10 Hz
    # the roll axis (small inertia, passively stable) can only be held softly.
    kd: {z: 45, roll: 0.5, yaw: 2.5}        # N s/m, N·m s/rad (z 60 cycled on the firmware)
    ki: {z: 0.7, roll: 0.05, yaw: 0.2}      # integral gains: reject buoyancy, battery and
                                            # thrust-per-command errors (0.5 in depth let
                                            # thrust x0.6 double the RMSE)
    switching: sat             # boundary layer instead of sign() (see the top)
    boundary: {z: 0.2, roll: 0.05, yaw: 0.1}    # S units (m/s, rad/s); heading 0.1 (with
                                                # ki 0.2) converges a 90 deg error by t_b,
                                                # 0.05 overshoots it to 3 deg after t_b
  tbg:
    alpha0: 1.005              # 1 + eps, as in the paper
    delta: 0.001               # 0 < delta << 1: e(t_b) = e(t0) (delta/(1+delta))^alpha0
    alpha_c: {z: 0.7, roll: 1.0, yaw: 2.0}  # slope after t_b, 1/s: below K_d/m so S stays
                                            # the fast loop and e the slow one (roll 2-4
                                            # made the roll loop ring at 10 Hz)

estimator:
  depth: kalman                # depth and heave rate: Bar30 fused with the IMU (see the top)
  yaw_rate: gyro               # heading rate from ATTITUDE's body rates (see the top)
  imu: scaled_imu2             # the accelerometer fused, asked for at 100 Hz; the 10 Hz loop
                               # feeds the filter the newest sample each step
  accel_noise: 0.5             # m/s^2 per IMU sample: the estimator's default (assumption)
  bias_walk: 0.01              # m/s^3: estimate the accelerometer's bias as a third state.
                               # Without it a bias of a few cm/s^2 (a MEMS part's; the
                               # simulator draws one per seed) shows up as depth error:
                               # seed 1 0.47 cm -> 0.20 cm; 0.003-0.03 do the same
  depth_noise_m: 0.005         # m, sigma of one Bar30 reading as the filter models it
                               # (covers noise, the 10 Pa ~ 1 mm quantisation and
                               # ArduPilot SITL's +-4 mm; 0.003, the default, cycled there)
  depth_delay_s: null          # the source's default age (SCALED_PRESSURE2: 0.04 s)

differentiator:                # the paper's Levant differentiator (eq. 38): here only the
  type: levant                 # roll (and unused pitch) rate, depth and heading have their own
  lambda1: 1.5
  lambda2: 1.1                 # (scaled by L^(1/2) and L per axis, NOTES 9)
  lipschitz: {z: 2.0, roll: 5.0, yaw: 2.0}   # bound on |f''|: m/s^2, rad/s^2
  init: first_sample
  lowpass_tau_s: 0.0           # Euler only

trajectory:                    # eq. 31, with w = 2 pi / T (NOTES 4)
  # z_d = 0.50 + 0.25 sin(2 pi t / 20) m; psi_d = 270 + 30 sin(2 pi t / 20) deg
  z:    {type: sinusoid, offset: 0.50, amplitude: 0.25, period_s: 20, phase_deg: 0}
  yaw:  {type: sinusoid, offset_deg: 270, amplitude_deg: 30, period_s: 20, phase_deg: 0}  # heading
  roll: {type: constant, value_deg: 0}     # desired roll = 0 (section 4)

mission:
  duration_s: 60               # controlled run length, s
  arm: true                    # arm before the run
  disarm_at_end: true          # and disarm after it
  depth_source: scaled_pressure2           # the Bar30 (ArduSub's second barometer)
  ready_timeout_s: 30.0        # wait this long for the vehicle's EKF after boot, s

safety:                        # leaving any of these stops the run
  heartbeat_timeout_s: 2.0     # vehicle heartbeat silence, s
  depth_stale_s: 0.5           # a 10 Hz Bar30: five readings missed
  attitude_stale_s: 0.5        # attitude older than this is stale, s
  min_depth_m: -0.2            # envelope, m positive down: a little above the surface...
  max_depth_m: 0.95            # ...to just above the 1.0 m pool floor

logging:
  dir: runs                    # run directories go under here
  tlog: true                   # also keep a MAVLink telemetry log

sim:                           # dry runs (url: sitl) only; the stock simulator otherwise
  seed: 0                      # seeds every random stream of the simulator
  initial_depth_m: 0.2         # start away from the reference (z_d(0) = 0.50 m)...
  initial_yaw_deg: 240         # ...and from psi_d(0) = 270 deg
  battery_v: 14.8              # the vehicle's real battery, V (the paper's 4S)
  floor_depth_m: 1.0           # the paper's pool is 1 m deep
  current_ned_mps: [0, 0, 0]   # still water in a pool, m/s NED
  current_sigma_mps: 0.0       # no current fluctuation, m/s
  depth_noise_m: 0.001         # Bar30 noise, m (the simulator's default)
  sensors:
    depth_rate_hz: 10          # the Bar30 converts at 10 Hz, as the paper read it (the
                               # MS5837 driver's own rate is 80 Hz); SCALED_PRESSURE2
                               # repeats the latest conversion in between, as ArduSub does
  vehicle: {}                  # the simulator's vehicle as it ships
