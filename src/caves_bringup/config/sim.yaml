# CAVES stub simulator: vehicles, tank, sensors and cameras (docs/simulation.md).
# Validated at start-up (caves_sim/sim_config.py); unknown keys are refused.

step_s: 0.00666666666666667   # RK4 integration step: 5 steps per 30 Hz camera frame
camera_rate_hz: 30.0

tank:                         # the paper's tank, 4.88 x 3.66 x 2.66 m; world z = 0 at the surface
  x: [-1.5, 2.16]             # 3.66 m
  y: [-0.9, 3.98]             # 4.88 m
  depth: 2.66
  wall_margin: 0.25           # robot centres stay this far from walls and floor
  water_density_kg_m3: 1000.0 # the tank's fresh water: the vehicles' buoyancy rho g V

auv:                          # BlueROV2 Heavy, von Benzon et al. 2022, Table A1
  mass: 13.5
  inertia: [0.26, 0.23, 0.37]
  added_mass: [6.36, 7.12, 18.68, 0.189, 0.135, 0.222]
  linear_damping: [13.7, 0.0, 33.0, 0.0, 0.8, 0.0]
  quadratic_damping: [141.0, 217.0, 190.0, 1.19, 0.47, 1.5]
  volume: 0.0134
  buoyancy_centre: [0.0, 0.0, 0.01]
  # eq:sys_inputs: tau = Lambda_K u. Chosen so that a constant command u holds the speed u at the
  # design point (0.1 m/s, 0.2 rad/s): Lambda = D_lin + D_quad * |u_design| (docs/simulation.md).
  lambda_k: [27.8, 21.7, 52.0, 0.238, 0.894, 0.3]
  # 4 vectored horizontal thrusters at 45 deg and 4 vertical (the Heavy frame), T200: +-30 N
  thrusters:
    - {position: [0.156, -0.111, 0.0], direction: [0.7071, 0.7071, 0.0], max_force: 30.0}
    - {position: [0.156, 0.111, 0.0], direction: [0.7071, -0.7071, 0.0], max_force: 30.0}
    - {position: [-0.156, -0.111, 0.0], direction: [0.7071, -0.7071, 0.0], max_force: 30.0}
    - {position: [-0.156, 0.111, 0.0], direction: [0.7071, 0.7071, 0.0], max_force: 30.0}
    - {position: [0.12, -0.218, 0.0], direction: [0.0, 0.0, 1.0], max_force: 30.0}
    - {position: [0.12, 0.218, 0.0], direction: [0.0, 0.0, 1.0], max_force: 30.0}
    - {position: [-0.12, -0.218, 0.0], direction: [0.0, 0.0, 1.0], max_force: 30.0}
    - {position: [-0.12, 0.218, 0.0], direction: [0.0, 0.0, 1.0], max_force: 30.0}

asv:                          # MallARD: no identified set is published; ours (docs/simulation.md)
  mass: 10.5
  inertia: [0.3, 0.3, 0.40]
  added_mass: [1.0, 1.0, 0.0, 0.0, 0.0, 0.05]
  linear_damping: [4.0, 4.0, 0.0, 0.0, 0.0, 0.5]
  quadratic_damping: [18.0, 18.0, 0.0, 0.0, 0.0, 0.4]
  volume: 0.0
  buoyancy_centre: [0.0, 0.0, 0.0]
  lambda_k: [5.8, 5.8, 0.0, 0.0, 0.0, 0.58]
  thrusters:                  # two along x at y = +-0.207 m, two along y at x = +-0.233 m, 10 N
    - {position: [0.0, 0.207, 0.0], direction: [1.0, 0.0, 0.0], max_force: 10.0}
    - {position: [0.0, -0.207, 0.0], direction: [1.0, 0.0, 0.0], max_force: 10.0}
    - {position: [0.233, 0.0, 0.0], direction: [0.0, 1.0, 0.0], max_force: 10.0}
    - {position: [-0.233, 0.0, 0.0], direction: [0.0, 1.0, 0.0], max_force: 10.0}

sensors:
  depth_noise_m: 0.005        # U pressure depth, Gaussian sigma
  attitude_noise_rad: 0.003   # U IMU roll, pitch, yaw
  pose_noise_m: 0.001         # S SLAM x, y (hector SLAM: millimetre level)
  pose_noise_rad: 0.002       # S SLAM yaw

cameras:                      # intrinsics and mountings come from config/vet.yaml
  corner_noise_px: 0.3        # geometric mode: Gaussian noise on each corner coordinate
  min_side_px: 12.0           # smaller tags are not detected
  border_px: 2.0              # every corner this far inside the image to count as seen
  # geometric mode in water: a tag in view is detected with the render mode's measured rate at
  # the optical depth c r of the patch it is seen through ([c r, rate], interpolated;
  # scripts/measure_water_curve.py)
  water_detection:
    auv: [[0.25, 1.0], [0.5, 1.0], [1.0, 1.0], [1.5, 1.0], [2.0, 1.0], [2.5, 1.0], [2.75, 0.999],
          [3.0, 0.974], [3.25, 0.478], [3.5, 0.0], [3.75, 0.0], [4.0, 0.0], [4.25, 0.0], [4.5, 0.0],
          [4.75, 0.0], [5.0, 0.0], [5.5, 0.0], [6.0, 0.0]]
    asv: [[0.25, 1.0], [0.5, 1.0], [1.0, 1.0], [1.5, 1.0], [2.0, 1.0], [2.5, 1.0], [2.75, 1.0],
          [3.0, 1.0], [3.25, 1.0], [3.5, 1.0], [3.75, 1.0], [4.0, 0.985], [4.25, 0.874],
          [4.5, 0.497], [4.75, 0.065], [5.0, 0.005], [5.5, 0.0], [6.0, 0.0]]
  render:                     # render mode: the images the detector nodelets read (docs/simulation.md)
    lens_blur_px: 0.7         # Gaussian sigma of the lens
    read_noise_grey: 2.0      # sensor noise variance = read^2 + shot_noise_gain * grey level
    shot_noise_gain: 0.05
    exposure_s: 0.02          # motion blur: the image moves for this long in each frame
    jpeg_quality: 80          # the USB cameras' MJPEG stream (0: uncompressed)
    scene:                    # per robot's camera, grey levels before the water
      auv:                    # U looks up: the bright surface behind S's shaded hull (backlit)
        {background_grey: 225, texture_grey: 12, tag_white_grey: 120, tag_black_grey: 12,
         veil_grey: 150}
      asv:                    # S looks down: U's tag lit from above over the darker floor
        {background_grey: 85, texture_grey: 20, tag_white_grey: 210, tag_black_grey: 18,
         veil_grey: 70}

water:                        # caves_sim/water.py; a scenario's `water:` names a preset or gives one
  default: tank
  presets:                    # c = beam attenuation (1/m); sighting range ~ 4.8 / c
    tank: {beam_attenuation_per_m: 0.25}       # 19 m: clean tank water (the paper's pool)
    clear_pond: {beam_attenuation_per_m: 1.0}  # 4.8 m
    murky_pond: {beam_attenuation_per_m: 3.0}  # 1.6 m
    very_murky: {beam_attenuation_per_m: 6.0}  # 0.8 m
