# A spinning start (3 rad/s about the body z axis) on flat ground, rest 2 m ahead.
name: spinning_start
initial:
  com: [0.0, 0.0, 1.1]
  velocity: [0.0, 0.0, 0.0]
  orientation: [0.70710678, 0.0, 0.0, 0.70710678]
  angular_velocity: [0.0, 0.0, 3.0]
goal:
  com: [0.0, 2.0, 1.1]
  rest: true
terrain:
  ground_height: 0.0
  features: []
