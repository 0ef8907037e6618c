# TOWR's flat ground: 2.5 m.
name: towr_flat
initial:
  com: [0.0, 0.0, 1.1]
  velocity: [0.0, 0.0, 0.0]
  orientation: [0.70710678, 0.0, 0.0, 0.70710678]
  angular_velocity: [0.0, 0.0, 0.0]
goal:
  com: [0.0, 2.5, 1.1]
  rest: true
terrain:
  ground_height: 0.0
  features: []
