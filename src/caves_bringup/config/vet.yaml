# CAVES Virtual Elastic Tether configuration, shared by both robots: each robot's master loads
# the same file (it describes both mountings, which the start-up connectivity check needs).
# Units: metres, seconds, radians. Frames: docs/frames.md. Every key is required and validated at
# start-up (caves_common/config.py); an unknown key is an error.

camera:                 # both robots: 640x480 Raspberry Pi USB camera, pinhole model
  width: 640
  height: 480
  fx: 533.0             # HFOV ~62 deg: the half-width at 1 m covers ~0.6 m (docs/parameters.md)
  fy: 533.0
  cx: 319.5
  cy: 239.5

tag_size_m: 0.15        # edge of the black square of each tag36h11 tag

# The paper's two gain sets. tether: K_s|p, K_e|p, K_e|d of Algorithm I acting on the normalised
# image error (docs/tether_law.md), and K_psi (not given in the paper; ours). auv/asv: the
# diagonal K_p, K_d of E^U and E^S (eq:E_design).
parameter_sets:
  sim:                  # simulation experiments (paper, sec. "Simulation Experiments")
    tether: {k_safe_p: 0.5, k_elastic_p: 1.0, k_elastic_d: 0.15, k_yaw: 0.5}
    auv: {kp: 0.5, kd: 0.15}
    asv: {kp: 5.0, kd: 5.0}
  tank:                 # real tank experiments (paper, sec. "Real tank experiments")
    tether: {k_safe_p: 0.35, k_elastic_p: 1.0, k_elastic_d: 0.15, k_yaw: 0.5}
    auv: {kp: 0.5, kd: 0.15}
    asv: {kp: 1.0, kd: 0.5}

tether:
  lost_grace_s: 0.5       # tag lost: hold the last tether command this long, then release it
  rate_filter_tau_s: 0.1  # low-pass time constant of c_tag_dot (0 = raw finite difference)
  rate_max_gap_s: 0.5     # detections further apart restart c_tag_dot at 0
  stale_timeout_s: 0.5    # no detection message at all for this long: safe command
  min_tag_area_px2: 16.0  # smaller tags are rejected as degenerate

# Line-of-sight recovery, our addition beyond Algorithm I (docs/tether_law.md, "Recovery"): after
# lost_grace_s each robot drives to where it predicts the other robot to be, then searches around
# it, then holds station. enabled: false restores the paper's behaviour (hold, then release).
recovery:
  enabled: true
  drift_decay_s: 1.5      # the other's velocity at loss decays with the vehicles' damping:
                          # BlueROV2 surge (m + X_udot) / X_u = (13.5 + 6.36) / 13.7 = 1.45 s
  give_up_s: 30.0         # then hold station with a warning (the search takes about 25 s)

auv:                      # U: BlueROV2 Heavy, upward camera, tag on top
  namespace: bluerov
  tag_id: 1               # the tag U carries, seen by S
  # base_link <- camera optical frame: image right = forward, so optical x = forward (+x),
  # y = left (+y), z = up: the image's wide axis covers the forward-back direction.
  camera_mount: {xyz: [0.10, 0.0, 0.05], rpy: [0.0, 0.0, 0.0]}
  # base_link <- tag frame, tag facing up, upright in S's image when the robots are aligned.
  tag_mount: {xyz: [-0.10, 0.0, 0.10], rpy: [3.141592653589793, 0.0, 0.0]}
  u_max: {x: 0.1, y: 0.1, z: 0.2, roll: 0.2, pitch: 0.2, yaw: 0.2}   # m/s, rad/s
  setpoint: {z: -1.0, roll: 0.0, pitch: 0.0}   # [z_d, phi_d, theta_d]
  self_state_timeout_s: 0.5
  self_state_rate_filter_tau_s: 0.3   # low-pass of the measured rates in E^U

asv:                      # S: MallARD, downward camera, tag underneath
  namespace: mallard
  tag_id: 0               # the tag S carries, seen by U
  # base_link <- camera optical frame: image right = forward, so optical x = forward (+x),
  # y = right (-y), z = down.
  camera_mount: {xyz: [-0.10, 0.0, -0.05], rpy: [3.141592653589793, 0.0, 0.0]}
  tag_mount: {xyz: [0.10, 0.0, -0.05], rpy: [0.0, 0.0, 0.0]}
  u_max: {x: 0.1, y: 0.1, yaw: 0.2}   # must equal U's (Algorithm I)
  waypoint_radius_m: 0.05   # a waypoint within this distance is reached
  wait_when_lost: true      # hold station while U's tag is not seen (docs/tether_law.md)
  self_state_timeout_s: 0.5
  self_state_rate_filter_tau_s: 0.3   # low-pass of the SLAM velocity in E^S (K_d = 5 in sim)
