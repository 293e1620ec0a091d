# S's mission on the robots (launch/asv.launch mission:=FILE): the mission planner's parameters,
# in the SLAM map frame. Types: goal {goal: [x, y, yaw]}, waypoints {points: [[x, y, yaw], ...]},
# lawnmower {spacing, margin} over area [x_min, x_max, y_min, y_max] (docs/robots.md).
mission: {type: lawnmower, spacing: 0.8, margin: 0.25}
area: [-1.5, 2.16, -0.9, 3.98]     # the paper's tank in its SLAM frame: measure yours
