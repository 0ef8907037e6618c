# A full flip: 2 pi about x during flight 0 (upright again at its end).
name: full_flip
initial:
  com: [0.0, 0.0, 1.1]
  velocity: [0.0, 0.0, 0.0]
  orientation: [0.70710678, 0.0, 0.0, 0.70710678]
  angular_velocity: [0.0, 0.0, 0.0]
goal:
  com: [0.0, 2.0, 1.1]
  rest: true
terrain:
  ground_height: 0.0
  features: []
constraints:
  orientation:
  - {flight_phase: 0, at: end, axis: x, angle: 6.283185307179586}
schedule: {dt_max: 0.05}
