# TOWR's slope: up 0.7 m over 1 m from y = 1, down again by y = 3, rest beyond.
name: towr_slope
initial:
  com: [0.0, 0.0, 1.1]
  velocity: [0.0, 0.0, 0.0]
  orientation: [0.70710678, 0.0, 0.0, 0.70710678]
  angular_velocity: [0.0, 0.0, 0.0]
goal:
  com: [0.0, 3.6, 1.1]
  rest: true
terrain:
  ground_height: 0.0
  features:
  - {type: slope, axis: y, start: 1.0, end: 2.0, height: 0.7}
  - {type: slope, axis: y, start: 2.0, end: 3.0, height: -0.7}
