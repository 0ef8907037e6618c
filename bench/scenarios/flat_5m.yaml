# Long flat hops: 5 m on flat ground, ending at rest.
name: flat_5m
initial:
  com: [0.0, 0.0, 1.1]
  velocity: [0.0, 0.0, 0.0]
  orientation: [0.70710678, 0.0, 0.0, 0.70710678]
  angular_velocity: [0.0, 0.0, 0.0]
goal:
  com: [0.0, 5.0, 1.1]
  rest: true
terrain:
  ground_height: 0.0
  features: []
