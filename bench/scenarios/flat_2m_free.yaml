# Flat hops with the paper's free end (no rest): 2 m.
name: flat_2m_free
initial:
  com: [0.0, 0.0, 1.1]
  velocity: [0.0, 0.0, 0.0]
  orientation: [0.70710678, 0.0, 0.0, 0.70710678]
  angular_velocity: [0.0, 0.0, 0.0]
goal:
  com: [0.0, 2.0, 1.1]
  rest: false
terrain:
  ground_height: 0.0
  features: []
