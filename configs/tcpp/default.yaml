# Task-consistent path planning (paper Sec. IV-A), stage `tcpp`. Every value repeats the stage's
# default so the file reads as the full story; `armstone stages tcpp` gives each key's unit and
# source. The smooth and regions stages reuse `validity` through the artifact's validity.json.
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

planner:                      # OMPL RRT* over the chart (s, base offset, relative yaw)
  range: 1.0
  goal_bias: 0.05
  rewire_factor: 1.1
  weight_s: 0.1               # chart metric weights, after the authors' 0.1 on s ...
  weight_offset: 1.0          # ... 1 on x, y ...
  weight_yaw: 0.3             # ... and 0.3 on cos/sin theta
  # RRT*'s cost: || w * difference || on (x, y, cos theta, sin theta, s); these are the square
  # roots of the authors' (1, 1, 0.3, 0.3, 0.1), so the cost is their sqrt(sum w d^2)
  # (TCPPBasic +RRT/Node.m). Today's earlier [1, 1, 0.3, 0.3, 0.1] weighed s 10x less.
  distance_weights: [1.0, 1.0, 0.5477225575051661, 0.5477225575051661, 0.31622776601683794]
  objective: tcpp
  graph_growth: 2.0           # "until the size of the underlying graph has doubled"
  time_limit_s: 300           # per layer
  start_samples: 16
  goal_samples: 64
  sample_batch: 512
  sample_batches: 8
  precheck_step_m: 0.1
  precheck_samples: 1
  frontier_scan_m: 1.0

transit:                      # the drive between layers, through free floor
  time_limit_s: 30
  range_m: 0.5
  margin_m: 1.5
  shortcut_passes: 3

checks:                       # the dense check of each finished path
  clearance_step_m: 0.2
  clearance_max_m: 0.3

plot:
  enabled: true
  dpi: 120
