# A 1.2 m gap, 3 m deep: the widest of the corpus.
name: gap_12
initial:
  com: [0.0, 0.0, 1.1]
  velocity: [0.0, 0.0, 0.0]
  orientation: [0.70710678, 0.0, 0.0, 0.70710678]
  angular_velocity: [0.0, 0.0, 0.0]
goal:
  com: [0.0, 2.6, 1.1]
  rest: true
terrain:
  ground_height: 0.0
  features:
  - {type: gap, axis: y, start: 0.7, end: 1.9, depth: 3.0}
