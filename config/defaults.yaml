# Defaults of every task. A task file (config/tasks/*.yaml) or the planner node's parameters
# override any key; unknown keys are rejected. Units: metres, kilograms, seconds, radians,
# newtons. World frame: z up, gravity along -z. See docs/task_files.md for every key.

robot:                                   # Table I of the paper
  body_size: [0.3, 0.3, 0.55]            # cuboid l_x, l_y, l_z
  mass: 80.0
  inertia: [2.6167, 2.6167, 1.2]         # principal moments, body frame
  friction_coefficient: 0.7              # mu
  nominal_height: 1.1                    # h_b: the kinematic box is centred this far below the CoM
  kinematic_box_size: [0.6, 0.6, 0.2]    # l^k, body frame: x, y in [-0.3, 0.3], z in [-1.2, -1.0]
  force_gain_max: 2.5                    # bound (j) on each friction-cone gain gamma, in units of m g
  gravity: 9.81

goal:
  rest: false                            # true: end in contact, still (v = 0, omega = 0), upright
  max_tilt: 0.0872664626                 # rad (5 deg): how far the body z axis may lean at rest

schedule:
  steps: auto                            # contact phases (C F C ... C), or auto: the planner chooses
  knots_per_phase: auto                  # intervals per phase, or auto: from the turns flights make
  dt_min: 0.02                           # bound (i); kept positive: dt sits in denominators
  dt_max: 0.08
  max_turn_per_interval: 0.6             # |beta| <= tan(turn / 4) (NOTES trap 2: rotation aliasing)
  max_stance_tilt_per_interval: 0.2      # ... and the roll and pitch of stance intervals (about the
                                         # body x, y axes): the zero-cost problem tumbles the body in
                                         # stance at 4-5 rad/s, where the re-integration drifts 0.4-0.5
                                         # rad (yaw_180, spinning_start); 0.3 still drifted 0.40 rad.
                                         # bench/scenarios.py at 10 s: 35/38 with 0.2, 32/38 with 0.6
                                         # (= max_turn_per_interval: no extra rows)
  max_steps: 12                          # the automatic schedule tries at most this many steps
  max_knots_per_phase: 40                # ... and at most this many knots per phase
  nominal_knots_per_phase: 10            # auto: knots per phase when no flight must turn (Case 1)
  coarse_knots_per_phase: 7              # auto: each step count is tried again with this many knots in
                                         # those phases (a different problem and guess: towr_stairs 5 x 10
                                         # stalls in its rotation, 5 x 7 converges in 28 iterations)
  nominal_hop_length: 0.8                # m: auto aims at flights this long (bench/goals.py)
  max_hop_length: 2.0                    # m: the longest flight the planner attempts (prechecks)
  max_climb_per_flight: 1.0              # m: the largest rise between footholds one flight attempts
  max_drop_per_flight: 1.5               # m: ... and the largest drop (the leg can brake 10 m g over
                                         # ~0.3 m of stroke: about 2.5 m of fall per stance at best)
  turn_utilisation: 0.5                  # auto knots and the guess: flights turn at this share of
                                         # the bound (0.3 rad per interval keeps the rotational
                                         # integrator's error near 0.1 rad over a flip)
  max_iterations_per_try: 100            # auto: a candidate not converged by then gives way to the next
                                         # (successful solves of the corpus take 5-35 iterations)
  stall_window: 25                       # auto: a try (but the last) also gives way once its smallest
  stall_factor: 0.7                      # violation has not fallen below this share of its value this
                                         # many iterations before (failing tries of the corpus plateau
                                         # by iteration 30-45; a 3 m hop converging slowly in 68 fell
                                         # by half: 0.5 stopped it)
  max_tries: 3                           # auto: at most this many candidates are solved per request
  max_turn_error: 0.03                   # rad: auto knots give a turning flight enough intervals that the
                                         # integrator's error (about turn^3 / (6 n^2)) stays below this

constraints:
  orientation: []

cost:                                    # objective weights; all zero = the paper's feasibility problem
  force: 0.0                             # sum of |f / m g|^2 dt
  limb_velocity: 0.0                     # sum of |foot velocity|^2 dt
  duration: 0.0                          # total time (s): the fastest maneuver

solver:
  constraint_tolerance: 5.0e-5           # Table I: maximum constraint violation
  max_iterations: 3000
  max_wall_time: 60.0                    # s
  print_level: 0                         # IPOPT verbosity 0..12
  linear_solver: mumps                   # MUMPS ships with the casadi wheel (HSL solvers do not)
  optimality_tolerance: 1.0e-6           # IPOPT tol; the objective is usually zero
  mu_strategy: adaptive
  stop_at_first_feasible: true           # zero-cost problems: stop at the first iterate within ...
  feasible_stop_tolerance: 1.0e-9        # ... this violation (any feasible point solves them); IPOPT
                                         # otherwise wanders on for 50-170 iterations on sensed maps
  feasible_grace_iterations: 5           # ... or the best iterate within half the constraint tolerance
                                         # once IPOPT leaves that region, or this many iterations after
                                         # the first one there
  hessian: exact                         # auto: a feasibility problem (zero cost) is solved with a
                                         # limited-memory (L-BFGS) Hessian first, then, if that fails,
                                         # again with the exact one; a cost gets the exact one. auto
                                         # halves the corpus' solve time but re-integrates the
                                         # somersault 0.182 rad off, not 0.172 (docs/formulation.md
                                         # "L-BFGS first"), so it is not the default
  limited_memory_history: 20             # L-BFGS pairs kept (IPOPT's 6: 33/38 against 34/38)
  quasi_newton_max_iterations: 100       # the L-BFGS solve gives way to the exact one after this many
                                         # iterations, or once it stalls (schedule.stall_*)
  polish_steps: 3                        # a feasibility problem's plan kept short of feasible_stop_tolerance
                                         # (up to constraint_tolerance / 2) is projected onto its
                                         # constraints by at most this many Gauss-Newton steps (0: off)
  polish_regularisation: 1.0e-12         # added to J J^T in those steps and the warm projection's
                                         # (dependent rows stay solvable)
  warm_goal_move: true                   # a warm start for a moved goal is moved to it (warm_shift.py)
  warm_projection_steps: 6               # a feasibility problem's warm start (a previous plan) is first
                                         # projected onto the constraints by at most this many
                                         # Gauss-Newton steps; if that reaches feasible_stop_tolerance
                                         # it is the plan, with no IPOPT iteration (0: off)
  warm_projection_within: 0.5            # ... a warm start violating them by at most this: measured,
                                         # shifted replans start at 0.07-0.24 and project; unshifted
                                         # ones at 0.78-0.95 (their start's momentum) do not
  projection_halvings: 2                 # a Gauss-Newton step (warm projection, polish) that does not
                                         # lower the violation is halved up to this many times
  projection_slow_in_a_row: 2            # a warm projection ends after this many slow steps in a row
                                         # (not converging: IPOPT takes over; 0: never): halved, or
  projection_slow_ratio: 0.5             # leaving more than this share of the violation before it

formulation:
  impulse_split: linear                  # "paper": eq. (11); "linear": exact for piecewise-linear forces
  quaternion_component_bound: 1.1        # box on knot quaternion components (unit anyway); without it
                                         # the gap task took 53 IPOPT iterations instead of 17
  clearance:                             # foot and body clearance between knots, against the sharp terrain
    samples_per_interval: 4              # M: each interval is checked at M + 1 points, ends included; the
                                         # envelope there is dilated by radius + (horizontal travel) / M
    body_samples_per_interval: 2         # the same for the body sphere (its radius already dilates it)
    foot_radius: 0.02                    # m: the foot clears the terrain dilated by this
    foot_margin: 0.005                   # extra height above the envelope
    body_margin: 0.01
    landing_flatness: 0.01               # at touchdown/lift-off the ground within the dilation rises at most this
    foothold_slope_share: 0.9            # footholds on ground no steeper than this share of mu (0.63 at mu 0.7)
    gap_edge_margin: 0.05                # footholds keep this far from a gap's edge
    travel_smoothing: 0.001              # m: |travel| is sqrt(dx^2 + dy^2 + this^2), differentiable at 0
  terrain_smoothing:
    height_tolerance: 0.005              # smoothing of each kink of an analytic profile, as a height error
    wall_slope: 5.0                      # slope that replaces vertical walls of gaps and blocks (steeper
                                         # walls made IPOPT regularise hard: stairs 15 vs 392 iterations)
    floor_wall_slope: 20.0               # ... of gaps in the floor (the foothold test): steep, so that the
                                         # floor of a 3 m gap drops within 0.15 m of its edge, not 0.6 m
    floor_max_wall_run: 0.05             # m: in the floor, the walls of rising features (blocks) take at
                                         # most this run, so that a tall narrow block (a 1 m stone 0.3 m
                                         # wide) keeps a landable top (at slope 5 its walls ate 0.4 m)
  gap_detection:                         # gaps on the start-goal line (analytic and gridded terrain):
    depth: 0.3                           # a run of terrain this far below the ground on both sides ...
    width_max: 1.5                       # ... within this distance is a gap: a flight must cross it
    step: 0.01                           # m between samples along the way (grids: half a cell)
  height_map:
    max_cells: 40000                     # spline coefficients after cropping and block reduction
    max_input_cells: 1000000             # larger maps are refused outright (memory and time bound)
    max_point_step: 64                   # bytes per cloud point (xyz float32 = 12; padded, with rgb and
                                         # intensity 32): messages beyond max_input_cells points of this
                                         # size are refused before they are even deserialised (a 999 x 999
                                         # cloud padded to 512 bytes a point was 511 MB, 2 GB of RSS)
    max_unknown_fraction: 0.5            # share of NaN cells tolerated
    map_margin: 0.3                      # positions stay this far inside a gridded map
    crop_margin: 1.5                     # m: a task's map is cropped to its start/goal box plus this
    crop_quantum: 0.5                    # m: crop windows snap to this grid (the node: its own params)
    max_dilation: 1.0                    # m: the envelope spline covers dilations up to this
    dilation_levels: 8                   # uniform dilation knots (dilation_step apart), then x1.25
    dilation_step: 0.02                  # m (or one spline cell if finer): an envelope at d is
                                         # made for up to d + 2 steps
    noise_threshold: 0.002               # m: a map whose estimated noise exceeds this is sensed noisy:
    surface_smoothing: 2                 # ... its surface median-filtered over 2 k + 1 cells (k = this),
    noise_allowance: 4.0                 # ... and footholds may deviate this many noise deviations
    spline_spacing: 0.025                # m: coarser maps get spline coefficients this fine (within
                                         # max_cells): the envelope's margin is counted in spline cells

guess:                                   # automatic initial guess ("linearly spaced", Section III)
  flight_clearance: 0.15                 # foot arc apex above the highest envelope point on its way
  dt: 0.05                               # initial knot duration, clipped to [dt_min, dt_max]
  force_weight: 0.1                      # the sketch made consistent with the dynamics: how much
                                         # stance forces (in m g) may differ from the weight vs the
                                         # CoM from the sketch (m), in the least squares
  leg_rounds: 0                          # then this many rounds with forces along the leg (no torque)

validation:                              # re-integration of a plan and its feasibility checks
  method: DOP853                         # scipy solve_ivp method (DOP853 or Radau)
  rtol: 1.0e-10
  atol: 1.0e-12
  samples_per_interval: 20               # dense checks between knots
  force_tolerance: 1.0                   # N: "no force" means below this
  foot_speed_tolerance: 1.0e-6           # m/s: "no foot motion" means below this
  friction_tolerance: 1.0e-6             # relative slack on |f_t| <= mu f_n
  contact_height_tolerance: 0.005        # m: foot on the sharp terrain at contact
  penetration_tolerance: 0.001           # m: foot and body may not go deeper than this
  kinematic_tolerance: 0.005             # m: leg box slack on the interpolated motion
  body_face_samples: 5                   # points per body-box edge for the terrain check
  max_com_rmse: 0.02                     # m, per axis, simulation vs plan
  max_orientation_error: 0.35            # rad, eq. (17), simulation vs plan
  max_goal_error: 0.05                   # m, simulated final CoM vs goal
  max_final_speed_error: 0.05            # m/s: simulated final CoM velocity vs goal (0 at rest)
  max_final_angular_speed_error: 0.1     # rad/s: simulated final body rate vs goal (0 at rest)
  rest_hold_time: 1.0                    # s: a rest plan is simulated on, final force held ...
  max_rest_drift: 0.01                   # m: ... and its CoM may move at most this meanwhile
