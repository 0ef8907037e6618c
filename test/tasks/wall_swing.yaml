# Test task: the foot must swing fast and low over a thin, sharp wall (2 cm wide, 0.35 m high)
# with only 6 knots per phase. The limb-velocity cost pulls the foot down onto its clearance
# constraints, so the wall ends up strictly between two flight knots: only the between-knot
# clearance keeps the foot out of it. It also drives the friction cone, the leg box and both
# dt bounds to their limits.
name: wall_swing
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
    - {type: block, axis: y, start: -0.01, end: 0.01, height: 0.35}
schedule:
  steps: 3
  knots_per_phase: 6
cost:
  limb_velocity: 1.0
