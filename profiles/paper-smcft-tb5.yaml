# The paper's SMC-FT experiment: model-free high-order sliding-mode control with
# predefined-time convergence, t_b = 5 s (paper section 3.4.3 and section 4; NOTES.md).
# Gains are the paper's (eq. 37 plus alpha_c, alpha0, delta) READ AS SI (NOTES 5): the
# paper gives no units, so what they do on this vehicle is reported as it comes out,
# not tuned away. All values are SI; keys ending in _deg are degrees.
# Load it with gcs.profile.load_profile("profiles/paper-smcft-tb5.yaml").

name: paper-smcft-tb5          # run directories and logs are named after this
description: >-
  Paper experiment, SMC-FT with t_b = 5 s: z_d = 0.50 + 0.25 sin(wt) m,
  psi_d = 270 + 30 sin(wt) deg, roll_d = 0, T = 20 s, 10 Hz loop, 60 s,
  Bar30 depth, Levant differentiator, pool floor at 1.0 m.

connection:
  url: sitl                    # in-process simulator; a real vehicle: udpin:0.0.0.0:14550
  gcs_sysid: 255               # our MAVLink system id (1..255)
  gcs_compid: 190              # our component id (0..255)
  vehicle_sysid: null          # null = the first submarine heartbeat seen
  heartbeat_timeout_s: 5.0     # wait this long for that first heartbeat

output:
  mode: manual_control         # MANUAL_CONTROL messages (or rc_override)
  max_thrust_fraction: 1.0     # scale on every axis command, (0, 1]

loop:
  rate_hz: 10                  # the paper's hardware limited the control loop to 10 Hz

controller:
  type: smcft                  # pid | asmc | smcft
  t_b_s: 5.0                   # predefined convergence time t_b after the controller starts, s
  axes: [z, roll, yaw]         # driven DOF; x, y and pitch get zero demand
  tau_limit: {z: 80, roll: 10, yaw: 10}   # clamp on tau_eta, N / N·m: roughly what the
                                          # T200s give at 14.8 V (not from the paper)
  smc:                         # eq. 35-37 (the rest of the gains "stay as defined in eq. 37")
    kappa: 5.0                 # S_d = S(t0) exp(-kappa t), 1/s
    ki: {z: 0.05, roll: 0.005, yaw: 0.001}  # K_i = diag[0, 0, 0.05, 0.005, 0, 0.001]
    kd: {z: 100, roll: 0.1, yaw: 0.1}       # K_d = diag[0, 0, 100, 0.1, 0, 0.1]
    switching: sign            # the paper's sign(); sat needs a boundary width
  tbg:                         # time-base generator gain alpha(t), eq. 27-29 (NOTES 1)
    alpha0: 1.005              # 1 + eps
    delta: 0.001               # 0 < delta << 1: e(t_b) = e(t0) (delta/(1+delta))^alpha0
    alpha_c: {z: 10, roll: 10, yaw: 5}      # alpha after t_b: 10 depth, 5 heading (paper);
                                            # roll is not given in the paper: 10, like depth
  target_feedforward: true     # a later target's (or leg's) move along the sliding surface fed
                               # forward on the nominal plant; unused by the paper's own run

differentiator:
  type: levant                 # Levant's robust exact differentiator, eq. 38
  lambda1: 1.5                 # the paper's gains (standard for Lipschitz constant 1)
  lambda2: 1.1                 # (scaled by L^(1/2) and L per axis, NOTES 9)
  lipschitz: 1.0               # L = 1 on every axis: exactly the paper's unscaled gains
  init: first_sample           # the paper starts at j0 = 0; NOTES 9 advises the first sample
                               # (override differentiator.init=zero for the literal paper)
  lowpass_tau_s: 0.0           # Euler only

trajectory:                    # eq. 31, with w = 2 pi / T (NOTES 4) and +w A cos (NOTES 3)
  # z_d = 0.50 + 0.25 sin(2 pi t / 20) m; psi_d = 270 + 30 sin(2 pi t / 20) deg
  z:    {type: sinusoid, offset: 0.50, amplitude: 0.25, period_s: 20, phase_deg: 0}
  yaw:  {type: sinusoid, offset_deg: 270, amplitude_deg: 30, period_s: 20, phase_deg: 0}  # heading
  roll: {type: constant, value_deg: 0}     # desired roll = 0 (section 4)

mission:
  duration_s: 60               # controlled run length, s
  arm: true                    # arm before the run
  disarm_at_end: true          # and disarm after it
  depth_source: scaled_pressure2           # the Bar30 (ArduSub's second barometer), 10 Hz

safety:                        # leaving any of these stops the run
  heartbeat_timeout_s: 2.0     # vehicle heartbeat silence, s
  depth_stale_s: 0.5           # depth older than this is stale, s (Bar30 at 10 Hz)
  attitude_stale_s: 0.5        # attitude older than this is stale, s
  min_depth_m: -0.2            # envelope, m positive down: a little above the surface...
  max_depth_m: 0.95            # ...to just above the 1.0 m pool floor

logging:
  dir: runs                    # run directories go under here
  tlog: true                   # also keep a MAVLink telemetry log

sim:                           # dry runs (url: sitl) only
  seed: 0                      # seeds every random stream of the simulator
  initial_depth_m: 0.2         # start away from the reference (z_d(0) = 0.50 m)...
  initial_yaw_deg: 240         # ...and from psi_d(0) = 270 deg
  battery_v: 14.8              # the paper's 4S battery, V
  floor_depth_m: 1.0           # the paper's pool is 1 m deep
  current_ned_mps: [0, 0, 0]   # still water in a pool, m/s NED
  current_sigma_mps: 0.0       # no current fluctuation, m/s
  depth_noise_m: 0.001         # Bar30 noise, m (it also quantises to ~2 mm)
  vehicle: {}                  # overrides for the simulator's vehicle parameters
  sensors: {depth_rate_hz: 10}  # the paper reads its Bar30 at 10 Hz (ArduSub's driver: 80 Hz)
