# Case 1 of the paper: jump over a triangular ridge (height half the nominal height 1.1 m,
# base span 0.2 m), 3 steps x 10 knots, Table I start and goal.
name: obstacle
initial:
  com: [0.0, -1.4, 1.1]
  velocity: [0.0, 0.0, 0.0]
  orientation: [0.70710678, 0.0, 0.0, 0.70710678]   # w, x, y, z
  angular_velocity: [0.0, 0.0, 0.0]                 # body frame
goal:
  com: [0.0, 0.9, 1.1]
terrain:
  ground_height: 0.0
  features:
    - {type: ridge, axis: y, center: 0.0, span: 0.2, height: 0.55}
schedule:
  steps: 3
  knots_per_phase: 10
