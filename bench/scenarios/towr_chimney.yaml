# TOWR's chimney, for one leg: from y = 1.0 to 2.5 a wall rising at slope 3 from
# x = 0.5 (1.5 m high) beside the path; hop along it and stop past it.
name: towr_chimney
initial:
  com: [0.0, 0.0, 1.1]
  velocity: [0.0, 0.0, 0.0]
  orientation: [0.70710678, 0.0, 0.0, 0.70710678]
  angular_velocity: [0.0, 0.0, 0.0]
goal:
  com: [0.0, 3.2, 1.1]
  rest: true
terrain:
  ground_height: 0.0
  features:
  - type: slope
    axis: x
    start: 0.5
    end: 1.0
    height: 1.5
    y: [1.0, 2.5]
