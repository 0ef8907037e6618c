# Parameters of planner_node (and, under simulator_node, of the simulator), with their defaults.
# Use as a ROS 2 parameters file: ros2 run hopper_planner planner_node --ros-args --params-file
# this.yaml. Every key is declared with a descriptor; invalid values are rejected with a reason.
planner_node:
  ros__parameters:
    frame_id: map                       # the planning frame; inputs in another frame are refused
    spin_period: 0.1                    # s: the executor spins in slices this long (signals are
                                        # handled between them)
    shutdown_timeout: 1.0               # s: on SIGINT/SIGTERM/SIGHUP the running solve is stopped and
                                        # the process exits about this soon (a build is abandoned)
    duplicate_check_period: 2.0         # s between checks for another node of this name on the domain
    log_throttle: 1.0                   # s: refused odometry / maps log at most one line per this (each
                                        # still gets its status); a 50 Hz flood filled a piped stdout
    record_dir: ""                      # a folder: every plan's messages, statuses, accepted maps, goals and
                                        # verdicts go into a rosbag2 MCAP bag planner_node_<UTC time> in it
    verdict_topic: /simulator_node/verdict  # verdicts recorded with the plans (only with record_dir)
    default_task: obstacle              # shipped task name or task file: terrain used without a
                                        # height map, plus formulation/guess/validation settings
    use_goal_orientation: false         # true: the final orientation equals the goal pose's
    quaternion_tolerance: 0.01          # |norm - 1| allowed in goal / odometry quaternions
    cache_size: 4                       # compiled NLPs kept (one per structure: maps of one window share one)
    warm_start: true                    # a goal's or replan's solve starts from the latest plan's solution
                                        # when its schedule has that plan's structure (else from the task's
                                        # guess); one that fails is solved again from the guess
    max_preemptions: 3                  # progress guarantee: after this many solves in a row were stopped
                                        # by newer goals or maps, the running one finishes (0: each finishes)
    queues:                             # subscription queue depths (read-only, set at start-up)
      goal: 100                         # a 50 Hz burst of goals while a build holds the interpreter
                                        # is queued, not dropped (depth 10 lost one: each gets a status)
      odometry: 100                     # odometry at the estimator's rate rides out a plan's publishing
    height_map:                         # size limits: formulation.height_map in defaults.yaml
      crop_margin: 1.5                  # m: maps are cropped to start/goal box plus this
      crop_quantum: 0.5                 # m: crop windows snap to this grid, so nearby goals share one NLP
      replan_threshold: 0.02            # m: a new map that moves the terrain under the running goal's
                                        # window by more than this replans it; less, the solve goes on
    odometry:                           # an Odometry replaces the start unless refused (status, warning):
      max_future: 1.0                   # s: stamped further ahead of this node's clock (also refused:
                                        # older than the odometry in use, and twists beyond the start
                                        # limits of config/limits.yaml)
      frame_id: odom                    # odometry may also come in this frame ("" = only frame_id) ...
      transform: [0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0]  # ... whose pose in frame_id is this static
                                        # transform: x, y, z, qw, qx, qy, qz (there is no TF lookup)
      child_frame_id: base_link         # the body frame the twist must be in ("" = not checked)
    replan:                             # replanning the latest goal while the robot moves (off: a plan per goal)
      on_odometry: false                # true: each accepted odometry replans the latest goal from it
      on_map: false                     # true: each new (not identical) height map replans it on that map
      max_rate: 2.0                     # Hz: at most this many replans a second; the latest state wins
    dense:
      rate: 100.0                       # Hz: ~/plan_dense samples the plan this often (hopper_planner/dense.py)
    markers:
      snapshots: 10                     # body boxes drawn along the plan
      force_scale: 0.0002               # m per N for force arrows
      max_terrain_points: 3000          # terrain cubes in ~/markers (serialising many costs time)
    robot:                              # Table I (see config/defaults.yaml)
      body_size: [0.3, 0.3, 0.55]
      mass: 80.0
      inertia: [2.6167, 2.6167, 1.2]
      friction_coefficient: 0.7
      nominal_height: 1.1
      kinematic_box_size: [0.6, 0.6, 0.2]
      force_gain_max: 2.5
      gravity: 9.81
    goal:                               # how goals end (task key goal.*)
      rest: true                        # stop at the goal: zero velocity, upright, in contact
      max_tilt: 0.0872664626            # rad (5 deg) the body may lean at rest
    schedule:
      steps: auto                       # contact phases, or auto (chosen per goal; an integer fixes it)
      knots_per_phase: auto             # intervals per phase, or auto
      max_steps: 12
      dt_min: 0.02
      dt_max: 0.08
      max_turn_per_interval: 0.6
      max_stance_tilt_per_interval: 0.2
    solver:
      constraint_tolerance: 5.0e-5
      max_iterations: 3000
      max_wall_time: 30.0               # s, all candidates and builds of one request: on a 2-core
                                        # machine the README's client example (a 0.3 m step, 2.4 m
                                        # from the default start) spends 9-11 s on a failing 4-step
                                        # candidate, then builds 5 steps in 8.4 s: 19.5-22 s in all
      print_level: 0
      hessian: auto                     # zero-cost goals solved with L-BFGS first (the exact
                                        # Hessian if that fails; a cost gets the exact one): first
                                        # goal 1.99 s against 3.67 s with exact, second goal 0.32
                                        # against 0.47 s (bench/latency.py --hessian exact). A plan
                                        # kept short of 1e-9 is projected onto the constraints
                                        # (solver.polish_steps), so rest goals stay exact
                                        # (docs/formulation.md "L-BFGS first")
    cost:
      force: 0.0
      limb_velocity: 0.0
      duration: 0.0
    initial:                            # start state used until an Odometry arrives on odom
      com: [0.0, -1.4, 1.1]
      velocity: [0.0, 0.0, 0.0]
      orientation: [0.70710678, 0.0, 0.0, 0.70710678]   # w, x, y, z
      angular_velocity: [0.0, 0.0, 0.0]                 # body frame

simulator_node:
  ros__parameters:
    frame_id: map
    spin_period: 0.1                    # s, as planner_node's
    shutdown_timeout: 1.0               # s, as planner_node's (a running integration is abandoned)
    duplicate_check_period: 2.0         # s, as planner_node's
    default_task: obstacle              # robot model, terrain and validation tolerances
    plan_topic: /planner_node/plan
    forces_topic: /planner_node/contact_forces
    plan_info_topic: /planner_node/plan_info   # which robot (and map, goal) each plan was made for
    plan_dense_topic: /planner_node/plan_dense # the dense reference, compared with the re-integration
    plan_info_wait: 0.5                 # s to wait for a plan's plan_info and dense plan; without them the
                                        # robot and the dense plan are not checked (robot_check, dense_check say so)
    robot_tolerance: 1.0e-6             # relative: a plan made for robot parameters further from ours is
                                        # not validated ("cannot validate: ... another robot")
    contact_speed: 1.0e-6               # m/s: the foot is in contact where it does not move
    rest_speed: 1.0e-4                  # m/s and rad/s: a plan ending slower claims to stop and is checked
                                        # at rest (the planner meets v = 0 to its constraint tolerance)
    crop_margin: 1.0                    # m of height map kept around the plan for the checks
    budget: 10.0                        # s per verdict: a plan whose re-integration takes longer (absurd
                                        # forces make the steps tiny) gets "cannot validate: budget exceeded"
    robot:
      body_size: [0.3, 0.3, 0.55]
      mass: 80.0
      inertia: [2.6167, 2.6167, 1.2]
      friction_coefficient: 0.7
      nominal_height: 1.1
      kinematic_box_size: [0.6, 0.6, 0.2]
      force_gain_max: 2.5
      gravity: 9.81

hopper_demo:                            # the main job (hopper-demo): scenario the publisher sends
  ros__parameters:
    task: obstacle                      # its terrain is sent as a height map, its goal as a goal pose
    map_resolution: 0.02
    map_x: [-0.6, 0.6]                  # extent of the published height map
    map_y: [-2.2, 1.7]
    timeout: 120.0                      # s to wait for the verdict
    figures: out/demo                   # where the PNG figures go ("" for none)
