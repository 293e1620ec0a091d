name: exp1_nominal
description: >
  The paper's experiment 1, nominal set-point: S guides U from the origin to
  x_d = [1, 1, -1, 0, 0, -1.57]; velocities and tether states should settle (paper: by 20 s).
duration: 40.0
seed: 1
camera_mode: geometric
parameters: sim
auv: {initial: [0.0, 0.0, -1.0, 0.0, 0.0, 0.0]}
asv: {initial: [0.0, 0.0, 0.0]}
mission: {type: goal, goal: [1.0, 1.0, -1.57]}
perturbations: []
currents: []
dropouts: []
