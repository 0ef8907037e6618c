# Stairs down: three 0.15 m steps down, rest at the bottom.
name: stairs_down
initial:
  com: [0.0, 0.0, 1.55]
  velocity: [0.0, 0.0, 0.0]
  orientation: [0.70710678, 0.0, 0.0, 0.70710678]
  angular_velocity: [0.0, 0.0, 0.0]
goal:
  com: [0.0, 2.5, 1.1]
  rest: true
terrain:
  ground_height: 0.0
  features:
  - {type: block, axis: y, start: -10.0, end: 0.75, height: 0.15}
  - {type: block, axis: y, start: -10.0, end: 1.25, height: 0.15}
  - {type: block, axis: y, start: -10.0, end: 1.75, height: 0.15}
