# Rough ground: smoothed random heights of 0.05 m amplitude (correlation 0.25 m), made by
# bench/terrains.py from the seed below as a 1 cm grid (the "analytic" source of this case).
name: rough_05
initial:
  com: [0.0, -1.4, 1.1]
  velocity: [0.0, 0.0, 0.0]
  orientation: [0.70710678, 0.0, 0.0, 0.70710678]
  angular_velocity: [0.0, 0.0, 0.0]
goal:
  com: [0.0, 1.2, 1.1]
terrain:
  ground_height: 0.0
  features: []
bench:
  rough: {amplitude: 0.05, correlation: 0.25, seed: 05}
