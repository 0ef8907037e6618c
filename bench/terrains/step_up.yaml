# A 0.3 m step up at y = 0.3 (the ground stays up).
name: step_up
initial:
  com: [0.0, -1.4, 1.1]
  velocity: [0.0, 0.0, 0.0]
  orientation: [0.70710678, 0.0, 0.0, 0.70710678]
  angular_velocity: [0.0, 0.0, 0.0]
goal:
  com: [0.0, 1.3, 1.4]
terrain:
  ground_height: 0.0
  features:
  - {type: block, axis: y, start: 0.3, end: 4.0, height: 0.3}
