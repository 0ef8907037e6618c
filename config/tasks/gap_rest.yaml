# The paper's gap task (config/tasks/gap.yaml), but ending at rest, upright, with the
# number of steps and knots per phase left to the planner (schedule: auto).
name: gap_rest
initial:
  com: [0.0, -1.4, 1.1]
  velocity: [0.0, 0.0, 0.0]
  orientation: [0.70710678, 0.0, 0.0, 0.70710678]
  angular_velocity: [0.0, 0.0, 0.0]
goal:
  com: [0.0, 0.9, 1.1]
  rest: true
terrain:
  ground_height: 0.0
  features:
  - {type: gap, axis: y, start: -0.5, end: 0.5, depth: 3.0}
schedule: {steps: auto}
