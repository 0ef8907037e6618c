# Stepping stones: a 1 m deep pit from y = 0.5 to 2.9 with three 0.3 m x 0.3 m
# stones, level with the ground, every 0.6 m; land only on stones.
name: stepping_stones
initial:
  com: [0.0, 0.0, 1.1]
  velocity: [0.0, 0.0, 0.0]
  orientation: [0.70710678, 0.0, 0.0, 0.70710678]
  angular_velocity: [0.0, 0.0, 0.0]
goal:
  com: [0.0, 3.6, 1.1]
  rest: true
terrain:
  ground_height: 0.0
  features:
  - type: gap
    axis: y
    start: 0.5
    end: 2.9
    depth: 1.0
    x: [-0.6, 0.6]
  - type: block
    axis: y
    start: 0.95
    end: 1.25
    height: 1.0
    x: [-0.15, 0.15]
  - type: block
    axis: y
    start: 1.55
    end: 1.85
    height: 1.0
    x: [-0.15, 0.15]
  - type: block
    axis: y
    start: 2.15
    end: 2.45
    height: 1.0
    x: [-0.15, 0.15]
