# Hold depth and heading where the vehicle is, until the operator stops it (issue 22,
# item 1): the tuned 50 Hz SMC-FT (profiles/tuned-smcft-50hz.yaml, its gains and
# estimator as they are, see its notes) with a hold on depth and heading instead of the
# paper's sinusoids. At the start the reference anchors at the depth and heading the
# app measures and holds them, roll level; no duration: `gcs run` ends it on Ctrl-C (or
# SIGTERM) as the operator's stop (neutral, overrides released, disarmed), the TUI on its
# stop key. A dry run needs an end: gcs dry-run profiles/hold-smcft-50hz.yaml --set
# mission.duration_s=60.

name: hold-smcft-50hz
description: >-
  Hold: depth and heading held where the vehicle is at the start, roll level, until
  the operator stops it; SMC-FT at 50 Hz with the tuned gains.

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
  trigger: sample              # a step per new ATTITUDE (~50 Hz): the newest attitude goes
                               # out at once; a watchdog falls back to the 50 Hz schedule

controller:
  type: smcft
  t_b_s: 5.0                   # predefined convergence time after the controller starts, s
  axes: [z, roll, yaw]         # driven DOF; x, y and pitch get zero demand
  tau_limit: {z: 80, roll: 8, yaw: 20}   # N / N·m: about what the T200s give at 14.8 V
  smc:
    kappa: 5.0                 # S_d decay, 1/s
    # K_d sets how hard S is pushed to 0: with mass m, S decays roughly as exp(-K_d t / m),
    # so K_d / m ~ 4-10 1/s (time constant 0.1-0.25 s, several loop periods at 50 Hz).
    # yaw stays 2.5: 5.0 limit-cycles the heading at 2.3 Hz (0.8 deg) with 50 ms more
    # sensor delay; 3.5 already halves that margin (0.23 deg there against 0.13).
    kd: {z: 150, roll: 2.0, yaw: 2.5}       # N s/m, N·m s/rad
    # ki: integral of sat(S_eta / boundary), rejects buoyancy and thrust-curve error. On
    # depth it is what limit-cycles against the estimate's lag: ki.z 1.0 already gives a
    # ~1.7 Hz, ~1 cm cycle in the stock simulator; 0.25 keeps it well clear.
    # ki.yaw 0.2 (was 0.05): the heading demand on the sinusoid is ~0.3 N·m, near the T200
    # deadband; with 0.05 a 12 V battery the app is not told about overshot every turn by
    # ~3 deg (1.4 deg RMSE, out of the 2 deg band); with 0.2, 0.36 deg. Drag x2: 0.35 -> 0.13.
    ki: {z: 0.25, roll: 0.05, yaw: 0.2}
    switching: sat             # boundary layer instead of sign() against chattering...
    # ...of this width in S units (m/s, rad/s). Depth 0.1 m/s (was 0.02): a narrower layer
    # is a higher gain inside it, and with the Bar30 + Kalman lag 0.02-0.05 gave a 1.7 Hz,
    # 0.5 cm oscillation that was most of the depth error.
    boundary: {z: 0.1, roll: 0.05, yaw: 0.05}
  tbg:
    alpha0: 1.005              # 1 + eps, as in the paper
    delta: 0.001               # 0 < delta << 1: e(t_b) = e(t0) (delta/(1+delta))^alpha0
    alpha_c: {z: 2.0, roll: 4.0, yaw: 2.0}  # slope after t_b, 1/s: below K_d/m so S stays
                                            # the fast loop and e the slow one
  # a new depth or heading (a leg, the operator's target) restarts the TBG on the new error;
  # its move along the sliding surface is fed forward on the nominal plant (M e'' + D(e')),
  # so the law corrects the model's error instead of chasing the whole move: 0.3 m in 2 s
  # overshoots 0.2-0.35 cm with it, 0.9 cm without on the simulator (gcs/runtime/control_stage.py;
  # on the firmware 0.9-1.8 against 0.8-1.1 cm, heading better: docs/operating.md)
  target_feedforward: true

estimator:
  depth: kalman                # Bar30 depth + IMU vertical specific force (gcs/control/estimators.py)
  imu: scaled_imu2             # the accelerometer ArduSub streams on request (up to 100 Hz)
  bias_walk: 0.01              # m/s^3: keep an accelerometer-bias state. Without it a MEMS
                               # bias (the simulator draws one per seed, an assumption of an
                               # ICM-20602-class IMU) leaves a constant 0.2-0.5 cm depth offset
                               # the depth integral cannot remove (it is in the estimate)
  yaw_rate: gyro               # ATTITUDE.yawspeed instead of differentiating the heading
  accel_noise: 0.1             # m/s^2 per IMU sample: trust the IMU between Bar30 values
                               # (see the top; the default 0.5 jittered on the firmware)
  depth_noise_m: 0.006         # m, one Bar30 value as the filter weighs it: 10 a second,
                               # each +-4 mm on ArduPilot SITL (the default 0.003 trusts it
                               # more than the firmware's IMU)
  # depth_delay_s: the source's default (the Bar30's ~40 ms conversion-and-stream age)

differentiator:                # still used for roll (and for depth/heading rate if the
                               # estimator above is set back to differentiator)
  type: levant
  lambda1: 1.5
  lambda2: 1.1                 # (scaled by L^(1/2) and L per axis, NOTES 9)
  lipschitz: {z: 2.0, roll: 5.0, yaw: 2.0}   # bound on |f''|: m/s^2, rad/s^2
  init: first_sample
  lowpass_tau_s: 0.0           # Euler only

trajectory:
  z:    {type: hold}             # the depth measured at the start
  yaw:  {type: hold}             # the heading measured at the start
  roll: {type: constant, value_deg: 0}

mission:
  duration_s: .inf            # until the operator stops it
  arm: true
  disarm_at_end: true
  depth_source: scaled_pressure2           # the Bar30, what a stock vehicle has (see the top);
                                           # global_position_int (the EKF's baro depth) also
                                           # works: ~0.2 cm, its offset varies more by seed

safety:
  heartbeat_timeout_s: 2.0
  depth_stale_s: 0.5           # the Bar30 gives a new depth at ~10 Hz even at a 50 Hz loop
  attitude_stale_s: 0.2        # the IMU streams much faster than depth
  min_depth_m: -0.2
  max_depth_m: 0.95            # just above the 1.0 m pool floor

pilot:                         # the pilot's sticks while the app holds (gcs/pilot, issue 22)
  input: auto                  # a gamepad if one is plugged in (else hold alone; the TUI: keys);
                               # gamepad: refuse without one; none: no sticks; --pilot FILE replays
  deadband: 0.05               # fraction of stick travel read as centred
  expo: 0.3                    # 0 linear .. 1 cubic: fine control near the centre
  gain: {surge: 0.5, sway: 0.5, roll: 0.0, pitch: 0.0}   # full stick, fraction of the frame's force
  ramp_s: 2.0                  # s from 0 to full surge/sway force: a step rocks it in pitch
  heave_rate_mps: 0.2          # full heave stick moves the held depth at this rate
  heave_accel_mps2: 2.0        # ... changing it this fast: released at 0.2 m/s it stops in 1 cm
  yaw_rate_deg: 30             # full yaw stick turns the held heading at this rate, deg/s
  yaw_accel_deg: 90            # deg/s^2: released at 30 deg/s it stops in 5 deg, smoothly
  heave_takeover: 0.9          # a heave stick past 90 % of travel flies heave directly (null: never)
  yaw_takeover: 0.9            # same for yaw
  tb_step_s: 0.5               # the t_b up/down buttons' step
  presets:                     # targets on buttons preset_1.. (depth m, heading_deg)
    - {depth: 0.5}
    - {depth: 0.8}
  gamepad:
    index: 0                   # the first pad SDL sees
    axes: {surge: -righty, sway: rightx, heave: lefty, yaw: leftx, roll: none, pitch: none}
    buttons:                   # SDL button: app action, or vehicle_N (ArduSub's own BTN N)
      start: arm
      back: disarm
      a: hold
      dpup: tb_up
      dpdown: tb_down
      x: preset_1
      y: preset_2
      leftstick: vehicle_7     # ArduSub default: camera tilt centre
      leftshoulder: vehicle_9  # camera tilt down
      rightshoulder: vehicle_10  # camera tilt up
      dpleft: vehicle_13       # lights dimmer
      dpright: vehicle_14      # lights brighter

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
