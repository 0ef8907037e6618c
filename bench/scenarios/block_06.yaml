# Climb onto a 0.6 m block and stand on it.
name: block_06
initial:
  com: [0.0, 0.0, 1.1]
  velocity: [0.0, 0.0, 0.0]
  orientation: [0.70710678, 0.0, 0.0, 0.70710678]
  angular_velocity: [0.0, 0.0, 0.0]
goal:
  com: [0.0, 2.0, 1.7]
  rest: true
terrain:
  ground_height: 0.0
  features:
  - {type: block, axis: y, start: 1.0, end: 10.0, height: 0.6}
