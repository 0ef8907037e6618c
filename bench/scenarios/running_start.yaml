# A running start (1.5 m/s along y) over the paper's ridge, rest after it.
name: running_start
initial:
  com: [0.0, 0.0, 1.1]
  velocity: [0.0, 1.5, 0.0]
  orientation: [0.70710678, 0.0, 0.0, 0.70710678]
  angular_velocity: [0.0, 0.0, 0.0]
goal:
  com: [0.0, 2.3, 1.1]
  rest: true
terrain:
  ground_height: 0.0
  features:
  - {type: ridge, axis: y, center: 1.0, span: 0.2, height: 0.55}
