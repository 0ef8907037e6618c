# A barrel roll: pi about the direction of travel (y) by the middle of flight 0.
name: barrel_roll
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
  - {flight_phase: 0, at: middle, axis: y, angle: 3.141592653589793}
schedule: {dt_max: 0.05}
