# A 0.8 m wide, 1 m deep gap.
name: gap_08
initial:
  com: [0.0, -1.4, 1.1]
  velocity: [0.0, 0.0, 0.0]
  orientation: [0.70710678, 0.0, 0.0, 0.70710678]
  angular_velocity: [0.0, 0.0, 0.0]
goal:
  com: [0.0, 1.3, 1.1]
terrain:
  ground_height: 0.0
  features:
  - {type: gap, axis: y, start: -0.4, end: 0.4, depth: 1.0}
