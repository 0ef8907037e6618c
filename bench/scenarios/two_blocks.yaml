# Two 0.3 m blocks in a row (0.4 m long, 0.6 m apart) to hop over, rest after them.
name: two_blocks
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
  - {type: block, axis: y, start: 0.8, end: 1.2, height: 0.3}
  - {type: block, axis: y, start: 1.8, end: 2.2, height: 0.3}
