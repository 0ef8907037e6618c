# TOWR's stairs: 0.2 m at 1.0 m, 0.4 m at 1.4 m, back to the ground at 2.4 m.
name: towr_stairs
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
  - {type: block, axis: y, start: 1.0, end: 2.4, height: 0.2}
  - {type: block, axis: y, start: 1.4, end: 2.4, height: 0.2}
