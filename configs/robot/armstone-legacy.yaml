# The geometry armstone used before issue 13 (mount 0.50 m ahead and 5 cm up, a 12 cm tool, the
# xArm URDF's own joint limits), kept as a named variant: the committed test robot
# (tests/data/armstone_robot, scripts/make_test_robot.py) is built from it, and the unit tests'
# numbers rest on it. configs/robot/armstone.yaml follows the authors' description instead.
name: armstone

arm:
  # xArm6 kinematics, limits and meshes as pybullet_data ships them (root link "world" is dropped;
  # the arm starts at link_base).
  urdf: pybullet_data://xarm/xarm6_robot.urdf
  package_dirs: []
  base_link: link_base
  flange_link: link6
  # Limits: null = the URDF's (xArm6 datasheet: J2 -118..120 deg, J3 -225..11 deg, J5 -97..180 deg,
  # J1/J4/J6 +-360 deg; 180 deg/s).
  q_lower: null
  q_upper: null
  qd_max: null
  # Home: nozzle pointing straight down (q2 + q3 + q5 = 0), its tip 16 cm above the floor and
  # 0.44 m ahead of the base's front face (chosen here: clear of the base and of fresh layers).
  q_home: [0.0, -0.2, -0.45, 0.0, 0.65, 0.0]

base:
  link: mobile_base
  # Paper Sec. III-A: 0.8 m x 0.62 m x 0.3 m, about 20 kg. The box sits on the floor (z in [0, 0.3]).
  size_m: [0.8, 0.62, 0.3]
  mass_kg: 20.0
  # Chosen here: a conservative mecanum base limit, 15x the 3 cm/s print speed (paper Sec. VI),
  # which leaves the MPC room to correct while printing.
  v_max_mps: [0.5, 0.5]
  omega_max_radps: 1.0

mount:
  # base2arm: pose of the xArm's link_base in the base frame. The paper mounts the arm at the
  # bottom of the base, at the front, to reach the ground (Sec. III-A) but gives no offset.
  # Chosen here: link_base 5 cm above the floor (the chassis' bottom plate) and 0.50 m ahead of
  # the base centre, i.e. its round foot (9.3 cm behind its origin) just clears the front face
  # at x = 0.40 m. Joint 2 then sits at 0.317 m, level with the top of the base, and the nozzle
  # reaches the floor from 0.25 m to about 0.85 m in front of the base's front face.
  xyz_m: [0.50, 0.0, 0.05]
  rpy_rad: [0.0, 0.0, 0.0]

tool:
  link: nozzle
  # flange2nozzle: the nozzle tip 12 cm out along the flange's z axis (chosen here: a compact
  # paste extruder body plus its 6 mm nozzle); the nozzle frame keeps the flange's axes, so its z
  # points out of the nozzle.
  xyz_m: [0.0, 0.0, 0.12]
  rpy_rad: [0.0, 0.0, 0.0]
  nozzle_diameter_m: 0.006   # paper Sec. III-A
  body_radius_m: 0.03        # chosen here: the extruder body's collision cylinder, 60 mm across
  mass_kg: 0.8               # chosen here: extruder, motor and nozzle, within the 5 kg payload

collision:
  # The xArm's collision OBJs are V-HACD decompositions (2-5 convex parts a link); checking each
  # part's hull is tight, checking the hull of their union (what one mesh gives placo) is not.
  split_convex_parts: true
  samples: 2000          # random configurations used to find pairs in permanent contact
  always_fraction: 0.95  # a pair touching in >= 95 % of them is left out (MoveIt's convention)
  mount_tolerance_m: 0.005
  seed: 0
