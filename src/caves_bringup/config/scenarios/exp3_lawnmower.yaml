name: exp3_lawnmower
description: >
  The paper's experiment 3: S leads U along a lawnmower over the tank (3 lanes 0.8 m apart,
  0.5 m inside the walls). The paper starts U at [1.1, -0.25], 1.1 m from S, where neither camera
  sees the other's tag: U starts at [0.05, -0.05] instead. Paper: distance below 0.2 m throughout.
duration: 240.0
seed: 3
camera_mode: geometric
parameters: sim
auv: {initial: [0.05, -0.05, -1.0, 0.0, 0.0, 0.0]}
asv: {initial: [0.0, 0.0, 0.0]}
mission: {type: lawnmower, spacing: 0.8, margin: 0.5}
perturbations: []
currents: []
dropouts: []
