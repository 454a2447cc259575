# The `paper` preset of the tcpp stage: the planner as the paper and the authors' code
# (JuliusSustarevas/TCPPBasic) have it, wherever armstone's default differs. Used by
# pipelines/bowtie-paper.yaml; every other value is configs/tcpp/default.yaml's.
seed: 0

validity:                     # isValid(b) = reach to p(s) and a footprint off earlier material
  ri_bound: 0.4               # TCPPBasic +RRT/entry_point.m: scene.iriThreshold = 0.4 while planning
  # TCPPBasic +RRT/AsRobot.m: bb = [0.8 + 0.15, 0.62 + 0.15] / 2, 7.5 cm added on each side
  footprint_margin_m: 0.075
  # TCPPBasic +RRT/Node.m to6FakesAround (c = 0.03) checked by Scene.m isValid7: the footprint
  # 3 cm ahead, behind, left and right and turned by +-0.03 rad must be collision-free too
  footprint_probe_m: 0.03
  footprint_probe_rad: 0.03
  # TCPPBasic +RRT/AsRobot.m rcp: only points on the outline of that box, res = 0.03 m apart,
  # are looked up (+RRT/Scene.m isInCollision), so the base may straddle printed lines
  footprint_check: perimeter
  footprint_spacing_m: 0.03
  # ...which is physical only while the chassis' bottom clears the print: the authors'
  # description puts it at ground_clearance = 0.012 + 0.025/2 + 0.152/2 = 0.1005 m
  # (JuliusSustarevas/ArmStone as_description/urdf/base/chasis.params.xacro); a taller print is
  # refused. The wheels, inside the outline near its corners, are not checked (nor by the authors).
  base_clearance_m: 0.1005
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
  # Not the authors' (their planner has no IK branch information, i.e. 'any'), kept: under 'any'
  # bowtie layer 4 is planned through RI only another branch reaches, which the MPC cannot follow.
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
