# Case 2 of the paper: leap over a 1 m gap (from y = -0.5 to 0.5, 3 m deep), 3 steps x 8 knots.
# The gap is assigned to the flight that crosses it (automatically, from the straight line
# between start and goal); footholds keep formulation.clearance.gap_edge_margin from its edges.
name: gap
initial:
  com: [0.0, -1.4, 1.1]
  velocity: [0.0, 0.0, 0.0]
  orientation: [0.70710678, 0.0, 0.0, 0.70710678]
  angular_velocity: [0.0, 0.0, 0.0]
goal:
  com: [0.0, 0.9, 1.1]
terrain:
  ground_height: 0.0
  features:
    - {type: gap, axis: y, start: -0.5, end: 0.5, depth: 3.0}
schedule:
  steps: 3
  knots_per_phase: 8
