# Test task: the wall_swing wall (2 cm wide, 0.35 m high, sharp) crossed with only 4 knots per
# phase: the foot passes it inside one flight interval about 0.2 m long (ten wall widths, more
# than the old fixed per-interval travel cap of 0.16 m), so the between-knot clearance must hold
# for a fast swing, with the dilation grown from the interval's own travel.
name: fast_wall_swing
initial:
  com: [0.0, -1.4, 1.1]
  velocity: [0.0, 0.0, 0.0]
  orientation: [0.70710678, 0.0, 0.0, 0.70710678]
  angular_velocity: [0.0, 0.0, 0.0]
goal:
  com: [0.0, 0.9, 1.1]
terrain:
  ground_height: 0.0
  features:
    - {type: block, axis: y, start: -0.01, end: 0.01, height: 0.35}
schedule:
  steps: 3
  knots_per_phase: 4
cost:
  limb_velocity: 1.0
