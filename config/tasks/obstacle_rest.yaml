# The paper's obstacle task (config/tasks/obstacle.yaml), but ending at rest, upright, with the
# number of steps and knots per phase left to the planner (schedule: auto).
name: obstacle_rest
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
  - {type: ridge, axis: y, center: 0.0, span: 0.2, height: 0.55}
schedule: {steps: auto}
