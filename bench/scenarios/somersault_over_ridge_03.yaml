# A somersault over a 0.3 m ridge: pi about x by the middle of flight 0.
name: somersault_over_ridge_03
initial:
  com: [0.0, 0.0, 1.1]
  velocity: [0.0, 0.0, 0.0]
  orientation: [0.70710678, 0.0, 0.0, 0.70710678]
  angular_velocity: [0.0, 0.0, 0.0]
goal:
  com: [0.0, 2.3, 1.1]
  rest: true
terrain:
  ground_height: 0.0
  features:
  - {type: ridge, axis: y, center: 0.8, span: 0.2, height: 0.3}
constraints:
  orientation:
  - {flight_phase: 0, at: middle, axis: x, angle: 3.141592653589793}
schedule: {dt_max: 0.05}
