# Turn over a gap: a 0.8 m gap and a final yaw of +90 deg.
name: gap_08_yaw90
initial:
  com: [0.0, 0.0, 1.1]
  velocity: [0.0, 0.0, 0.0]
  orientation: [0.70710678, 0.0, 0.0, 0.70710678]
  angular_velocity: [0.0, 0.0, 0.0]
goal:
  com: [0.0, 2.2, 1.1]
  rest: true
  orientation: [0.0, 0.0, 0.0, 1.0]
terrain:
  ground_height: 0.0
  features:
  - {type: gap, axis: y, start: 0.7, end: 1.5, depth: 3.0}
