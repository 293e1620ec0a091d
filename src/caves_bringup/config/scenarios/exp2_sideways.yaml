name: exp2_sideways
description: >
  The paper's experiment 2 with the same 15 N, 2 s push on U turned to -y: sideways to U's body,
  along both images' narrow axis, so that both lines of sight are lost at once (the paper's own
  push happens to leave one view alive). With Algorithm I alone the formation is lost for good;
  the recovery (docs/tether_law.md) brings the robots back together.
duration: 60.0
seed: 7
camera_mode: geometric
parameters: sim
auv: {initial: [0.1, 0.0, -1.0, 0.0, 0.0, 0.0]}
asv: {initial: [0.1, 0.0, 0.0]}
mission: {type: goal, goal: [0.1, 3.0, 0.0]}
perturbations:
  - {robot: auv, when: {y_above: 0.75}, force: [0.0, -15.0, 0.0], duration: 2.0}
currents: []
dropouts: []
