# A real slope: 0.7 m rise over 1 m (the C++ peer's slope), onto a plateau.
name: slope
initial:
  com: [0.0, -1.4, 1.1]
  velocity: [0.0, 0.0, 0.0]
  orientation: [0.70710678, 0.0, 0.0, 0.70710678]
  angular_velocity: [0.0, 0.0, 0.0]
goal:
  com: [0.0, 1.6, 1.8]
terrain:
  ground_height: 0.0
  features:
  - {type: slope, axis: y, start: -0.5, end: 0.5, height: 0.7}
