# The paper's somersault task (config/tasks/somersault.yaml), but ending at rest, upright, with the
# number of steps and knots per phase left to the planner (schedule: auto).
name: somersault_rest
initial:
  com: [0.0, -1.4, 1.1]
  velocity: [0.0, 0.0, 0.0]
  orientation: [0.70710678, 0.0, 0.0, 0.70710678]
  angular_velocity: [0.0, 0.0, 0.0]
goal:
  com: [0.0, 0.9, 1.1]
  rest: true
terrain:
  ground_height: 0.0
  features: []
schedule: {steps: auto, dt_max: 0.05}
constraints:
  orientation:
  - {flight_phase: 0, at: middle, axis: x, angle: 3.141592653589793}
