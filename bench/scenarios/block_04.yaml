# Climb onto a 0.4 m block and stand on it.
name: block_04
initial:
  com: [0.0, 0.0, 1.1]
  velocity: [0.0, 0.0, 0.0]
  orientation: [0.70710678, 0.0, 0.0, 0.70710678]
  angular_velocity: [0.0, 0.0, 0.0]
goal:
  com: [0.0, 2.0, 1.5]
  rest: true
terrain:
  ground_height: 0.0
  features:
  - {type: block, axis: y, start: 1.0, end: 10.0, height: 0.4}
