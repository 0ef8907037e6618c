# A 0.3 m ridge with a 0.4 m base across the way.
name: ridge_03
initial:
  com: [0.0, -1.4, 1.1]
  velocity: [0.0, 0.0, 0.0]
  orientation: [0.70710678, 0.0, 0.0, 0.70710678]
  angular_velocity: [0.0, 0.0, 0.0]
goal:
  com: [0.0, 1.2, 1.1]
terrain:
  ground_height: 0.0
  features:
  - {type: ridge, axis: y, center: 0.0, span: 0.4, height: 0.3}
