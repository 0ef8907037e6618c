# Case 3 of the paper: a somersault, pi about the world x axis at the middle of the first
# flight, 4 steps x 15 knots on flat ground. Short knots (dt_max 0.05 s) and the per-interval
# turn bound keep the rotation resolved (NOTES trap 2).
name: somersault
initial:
  com: [0.0, -1.4, 1.1]
  velocity: [0.0, 0.0, 0.0]
  orientation: [0.70710678, 0.0, 0.0, 0.70710678]
  angular_velocity: [0.0, 0.0, 0.0]
goal:
  com: [0.0, 0.9, 1.1]
terrain:
  ground_height: 0.0
  features: []
schedule:
  steps: 4
  knots_per_phase: 15
  dt_max: 0.05
constraints:
  orientation:
    - {flight_phase: 0, at: middle, axis: x, angle: 3.141592653589793}
