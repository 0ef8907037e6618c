# TOWR's gap: 0.5 m wide from 1.0 m, 1.5 m deep.
name: towr_gap
initial:
  com: [0.0, 0.0, 1.1]
  velocity: [0.0, 0.0, 0.0]
  orientation: [0.70710678, 0.0, 0.0, 0.70710678]
  angular_velocity: [0.0, 0.0, 0.0]
goal:
  com: [0.0, 2.2, 1.1]
  rest: true
terrain:
  ground_height: 0.0
  features:
  - {type: gap, axis: y, start: 1.0, end: 1.5, depth: 1.5}
