name: dropout
description: >
  The paper's real-tank failure: U's upward camera loses S's tag under overhead light for 5 s
  (from t = 8 s) while S still sees U; a weak current (3 cm/s in -x) drifts U meanwhile. VET
  holds the formation (S waits over U); the baseline breaks (S leaves U behind).
duration: 60.0
seed: 11
camera_mode: geometric
parameters: sim
auv: {initial: [0.1, 0.0, -1.0, 0.0, 0.0, 0.0]}
asv: {initial: [0.1, 0.0, 0.0]}
mission: {type: goal, goal: [0.1, 3.0, 0.0]}
perturbations: []
currents:
  - {robot: auv, velocity: [-0.03, 0.0, 0.0]}
dropouts:
  - {camera: auv, start: 8.0, duration: 5.0}
