# Test task: the paper's obstacle jump on slippery ground (mu = 0.3), as fast as possible
# (cost.duration). The fastest plan pushes as hard as the force bound (j) allows, as
# sideways as the friction cone (f) allows, with the leg at the edge of its box (h) and knot
# durations at both bounds (i).
name: fastest_low_friction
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
    - {type: ridge, axis: y, center: 0.0, span: 0.2, height: 0.55}
robot:
  friction_coefficient: 0.3
schedule:
  steps: 3
  knots_per_phase: 10
cost:
  duration: 1.0
