# Stairs up: two 0.25 m steps, 0.6 m deep, rest on the top.
name: stairs_up_steep
initial:
  com: [0.0, 0.0, 1.1]
  velocity: [0.0, 0.0, 0.0]
  orientation: [0.70710678, 0.0, 0.0, 0.70710678]
  angular_velocity: [0.0, 0.0, 0.0]
goal:
  com: [0.0, 2.2, 1.6]
  rest: true
terrain:
  ground_height: 0.0
  features:
  - {type: block, axis: y, start: 0.8, end: 10.0, height: 0.25}
  - {type: block, axis: y, start: 1.4, end: 10.0, height: 0.25}
