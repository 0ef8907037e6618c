# Stairs up: three 0.15 m steps, 0.5 m deep, rest on the top.
name: stairs_up
initial:
  com: [0.0, 0.0, 1.1]
  velocity: [0.0, 0.0, 0.0]
  orientation: [0.70710678, 0.0, 0.0, 0.70710678]
  angular_velocity: [0.0, 0.0, 0.0]
goal:
  com: [0.0, 2.5, 1.55]
  rest: true
terrain:
  ground_height: 0.0
  features:
  - {type: block, axis: y, start: 0.75, end: 10.0, height: 0.15}
  - {type: block, axis: y, start: 1.25, end: 10.0, height: 0.15}
  - {type: block, axis: y, start: 1.75, end: 10.0, height: 0.15}
