# Task-consistent path planning (paper Sec. IV-A), stage `tcpp`. The blocks derived from the
# domain's settings (planner, transit) carry only what differs from their defaults; `armstone
# stages tcpp` gives each key's default, unit and source. The smooth and regions stages reuse
# `validity` through the artifact's validity.json.
seed: 0

validity:                     # isValid(b) = reach to p(s) and a footprint off earlier material
  ri_bound: 0.4               # the authors' planner
  footprint_margin_m: 0.02    # per side, on top of the 0.8 m x 0.62 m base box (Sec. III-A)
  footprint_probe_m: 0.0      # no collision-only probes (the authors: 0.03; see configs/tcpp/paper.yaml)
  footprint_probe_rad: 0.0
  # the whole base box must be off earlier material (chosen here: the belly is not assumed to
  # clear anything; the authors check only its outline, see configs/tcpp/paper.yaml)
  footprint_check: rectangle
  footprint_spacing_m: 0.03   # 'perimeter' only: the authors' res (TCPPBasic +RRT/AsRobot.m)
  base_clearance_m: 0.1005    # 'perimeter' only: ArmStone as_description chasis.params.xacro ground_clearance
  footprint_resolution_m: 0.01
  footprint_yaw_bins: 90
  motion_resolution_m: 0.02   # dense motion checks: base position and s ...
  motion_resolution_rad: 0.02 # ... and yaw
  anchor_smoothing_m: 0.25    # the planning chart follows p(s) smoothed over a few infill zig-zags
  track_step_m: 0.0025        # the task's 2.5 mm sampling (Sec. VI)
  reach_extent_m: 1.5
  reach_step_m: 0.01
  # IK branch class the robot prints in (armstone.robot.branches): only its RI counts. 'home' is
  # the class of the robot's q_home (front-up for configs/robot/armstone.yaml). Chosen here:
  # the MPC cannot change branch while a layer prints, so RI that only another branch reaches is
  # unusable (bowtie layer 4 started over the shoulder under 'any'); the authors' planner has no
  # branch information (TCPPBasic +RRT/Scene.m isIRM).
  branch: home

# planner: (OMPL RRT* over the chart) and transit: (the drive between layers) keep their
# defaults, each documented with its source in armstone/plan/tcpp_settings.py and
# armstone/plan/transit.py (`armstone stages tcpp`): among them the authors' metric and cost
# weights (TCPPBasic +RRT/Node.m) and Sec. IV-A's graph doubling.

checks:                       # the dense check of each finished path
  clearance_step_m: 0.2
  clearance_max_m: 0.3

plot:
  enabled: true
  dpi: 120
