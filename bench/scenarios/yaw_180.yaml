# Turn around: end 1.5 m ahead facing back (yaw 180 deg).
name: yaw_180
initial:
  com: [0.0, 0.0, 1.1]
  velocity: [0.0, 0.0, 0.0]
  orientation: [0.70710678, 0.0, 0.0, 0.70710678]
  angular_velocity: [0.0, 0.0, 0.0]
goal:
  com: [0.0, 1.5, 1.1]
  rest: true
  orientation: [0.70710678, 0.0, 0.0, -0.70710678]
terrain:
  ground_height: 0.0
  features: []
