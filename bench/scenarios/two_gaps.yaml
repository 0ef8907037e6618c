# Two 0.5 m gaps 0.8 m apart.
name: two_gaps
initial:
  com: [0.0, 0.0, 1.1]
  velocity: [0.0, 0.0, 0.0]
  orientation: [0.70710678, 0.0, 0.0, 0.70710678]
  angular_velocity: [0.0, 0.0, 0.0]
goal:
  com: [0.0, 3.0, 1.1]
  rest: true
terrain:
  ground_height: 0.0
  features:
  - {type: gap, axis: y, start: 0.6, end: 1.1, depth: 3.0}
  - {type: gap, axis: y, start: 1.9, end: 2.4, depth: 3.0}
