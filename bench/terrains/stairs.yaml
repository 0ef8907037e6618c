# Three 0.15 m steps, 0.5 m treads.
name: stairs
initial:
  com: [0.0, -1.4, 1.1]
  velocity: [0.0, 0.0, 0.0]
  orientation: [0.70710678, 0.0, 0.0, 0.70710678]
  angular_velocity: [0.0, 0.0, 0.0]
goal:
  com: [0.0, 1.6, 1.55]
terrain:
  ground_height: 0.0
  features:
  - {type: block, axis: y, start: -0.5, end: 4.0, height: 0.15}
  - {type: block, axis: y, start: 0.0, end: 4.0, height: 0.15}
  - {type: block, axis: y, start: 0.5, end: 4.0, height: 0.15}
