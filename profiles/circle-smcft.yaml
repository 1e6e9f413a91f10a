# Beyond the paper (its future work, section 5): the x and y axes with the same SMC-FT.
# A 1.5 m circle at ~0.16 m/s, heading along the path, 0.5 m deep, t_b = 10 s.
# Needs a position source: LOCAL_POSITION_NED from a DVL (the simulator's DVL model below);
# a stock ArduSub without positioning sends none, and gcs then refuses to start.
name: circle-smcft
description: SMC-FT on x, y, depth and heading; circle of 1.5 m, heading along the path.

connection: {url: sitl}
loop: {rate_hz: 50}
controller:
  type: smcft
  t_b_s: 10.0
  axes: [x, y, z, roll, yaw]
  tau_limit: {x: 40, y: 40, z: 80, roll: 8, yaw: 20}   # N / N·m
  smc:
    kappa: 5.0
    kd: {x: 60, y: 80, z: 150, roll: 2.0, yaw: 2.5}
    ki: {x: 0.05, y: 0.05, z: 0.5, roll: 0.05, yaw: 0.05}
    switching: sat
    boundary: {x: 0.02, y: 0.02, z: 0.02, roll: 0.05, yaw: 0.05}
  tbg: {alpha0: 1.005, delta: 0.001, alpha_c: {x: 1.0, y: 1.0, z: 2.0, roll: 4.0, yaw: 2.0}}
differentiator:
  type: levant
  lipschitz: {x: 0.5, y: 0.5, z: 2.0, roll: 5.0, yaw: 2.0}
trajectory:
  plane: {type: circle, center: [0.0, 0.0], radius: 1.5, period_s: 60, clockwise: true, start_deg: 0}
  yaw: {type: along_path}          # or a fixed heading: {type: constant, value_deg: 0}
  z: {type: constant, value: 0.5}
  roll: {type: constant, value_deg: 0}
mission:
  duration_s: 60
  depth_source: local_position_ned
safety: {min_depth_m: -0.2, max_depth_m: 5.0}
sim:
  initial_depth_m: 0.2
  initial_yaw_deg: 45
  positioning: true            # a DVL (Water Linked A50-like: 8 Hz, dead-reckoned x/y)
