# A 1.0 m gap (the paper's width), 3 m deep.
name: gap_10
initial:
  com: [0.0, 0.0, 1.1]
  velocity: [0.0, 0.0, 0.0]
  orientation: [0.70710678, 0.0, 0.0, 0.70710678]
  angular_velocity: [0.0, 0.0, 0.0]
goal:
  com: [0.0, 2.4, 1.1]
  rest: true
terrain:
  ground_height: 0.0
  features:
  - {type: gap, axis: y, start: 0.7, end: 1.7, depth: 3.0}
