# A 0.3 m step down at y = -0.2 (start on the high side).
name: step_down
initial:
  com: [0.0, -1.4, 1.4]
  velocity: [0.0, 0.0, 0.0]
  orientation: [0.70710678, 0.0, 0.0, 0.70710678]
  angular_velocity: [0.0, 0.0, 0.0]
goal:
  com: [0.0, 1.2, 1.1]
terrain:
  ground_height: 0.0
  features:
  - {type: block, axis: y, start: -4.0, end: -0.2, height: 0.3}
