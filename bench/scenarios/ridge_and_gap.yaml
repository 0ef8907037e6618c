# A 0.3 m ridge, then a 0.6 m gap.
name: ridge_and_gap
initial:
  com: [0.0, 0.0, 1.1]
  velocity: [0.0, 0.0, 0.0]
  orientation: [0.70710678, 0.0, 0.0, 0.70710678]
  angular_velocity: [0.0, 0.0, 0.0]
goal:
  com: [0.0, 3.2, 1.1]
  rest: true
terrain:
  ground_height: 0.0
  features:
  - {type: ridge, axis: y, center: 0.8, span: 0.2, height: 0.3}
  - {type: gap, axis: y, start: 1.7, end: 2.3, depth: 3.0}
