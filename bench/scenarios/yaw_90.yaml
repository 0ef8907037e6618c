# Turn on the spot: end 1 m ahead with a yaw of +90 deg.
name: yaw_90
initial:
  com: [0.0, 0.0, 1.1]
  velocity: [0.0, 0.0, 0.0]
  orientation: [0.70710678, 0.0, 0.0, 0.70710678]
  angular_velocity: [0.0, 0.0, 0.0]
goal:
  com: [0.0, 1.0, 1.1]
  rest: true
  orientation: [0.0, 0.0, 0.0, 1.0]
terrain:
  ground_height: 0.0
  features: []
