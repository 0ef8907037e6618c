# TOWR's block: 0.5 m high from 0.7 to 4.2 m; climb it and stand on it.
name: towr_block
initial:
  com: [0.0, 0.0, 1.1]
  velocity: [0.0, 0.0, 0.0]
  orientation: [0.70710678, 0.0, 0.0, 0.70710678]
  angular_velocity: [0.0, 0.0, 0.0]
goal:
  com: [0.0, 2.0, 1.6]
  rest: true
terrain:
  ground_height: 0.0
  features:
  - {type: block, axis: y, start: 0.7, end: 4.2, height: 0.5}
