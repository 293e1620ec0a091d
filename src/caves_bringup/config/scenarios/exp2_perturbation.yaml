name: exp2_perturbation
description: >
  The paper's experiment 2: S leads U from y = 0 towards y = 3 m; while U passes y = 0.75 m a
  force of 15 N in -x pushes it for 2 s (the paper gives no magnitude; this one takes U near the
  edge of both views). VET must recover (paper: back below 0.6 m within 5 s); the baseline breaks.
  Duration 60 s instead of the paper's plot: S slows while the tether holds it back.
duration: 60.0
seed: 7
camera_mode: geometric
parameters: sim
auv: {initial: [0.1, 0.0, -1.0, 0.0, 0.0, 0.0]}
asv: {initial: [0.1, 0.0, 0.0]}
mission: {type: goal, goal: [0.1, 3.0, 0.0]}
perturbations:
  - {robot: auv, when: {y_above: 0.75}, force: [-15.0, 0.0, 0.0], duration: 2.0}
currents: []
dropouts: []
