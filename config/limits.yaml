# Bounds on the task values whose size drives the physics or the cost of a plan. A task (or a
# planner_node parameter set) outside them is refused with the reason before anything is
# built. [low, high], inclusive; see docs/task_files.md "Limits".
robot:
  mass: [0.5, 1000.0]                  # kg (the paper's robot: 80); 1e9 planned 5.8e10 N and left the
                                       # simulator crawling
  inertia: [1.0e-3, 1000.0]            # kg m^2, each principal moment (paper: 2.6, 2.6, 1.2)
  body_size: [0.02, 5.0]               # m, each side
  kinematic_box_size: [0.01, 5.0]      # m, each side
  nominal_height: [0.05, 10.0]         # m
  friction_coefficient: [0.01, 5.0]
  force_gain_max: [0.01, 50.0]         # per friction-cone gain, in units of m g
  gravity: [0.1, 100.0]                # m/s^2
initial:
  max_speed: 10.0                      # m/s: no hop starts faster (a 2 m hop at 45 deg: 4.4 m/s)
  max_angular_speed: 30.0              # rad/s (a flip in 0.4 s of flight turns at 16)
schedule:
  max_intervals: 600                   # knot intervals of one NLP (2 steps - 1 phases x knots): the
                                       # build's time and memory grow with them (70 intervals: 1.4 s)
dense:
  rate: [1.0, 1000.0]                  # Hz of ~/plan_dense (a 3 s plan at 1 kHz: 3001 points)
replan:
  max_rate: [0.1, 20.0]                # Hz: replans a second (planner_node checks at 20 Hz)
