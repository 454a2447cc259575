# Armstone: a holonomic mecanum base carrying a uFactory xArm6 with a 6 mm nozzle extruder
# (paper Sec. III-A). Every other arm or base is a change of this file.
name: armstone

arm:
  # xArm6 kinematics, limits and meshes as pybullet_data ships them (root link "world" is dropped;
  # the arm starts at link_base).
  urdf: pybullet_data://xarm/xarm6_robot.urdf
  package_dirs: []
  base_link: link_base
  flange_link: link6
  # The authors' limits (JuliusSustarevas/ArmStone, as_description/robots/as.generated.urdf, joints
  # xarmjoint1-6, built from as.xacro with limited:=true): J1/J4/J6 +-3.11017672705 rad (0.99 pi,
  # where pybullet_data's URDF allows +-2 pi), J2 -2.059..2.0944, J3 -3.11017672705..0.19198
  # (pybullet_data: -3.927), J5 -1.69297..3.11017672705 (pybullet_data: pi). The link offsets of
  # both URDFs are the same.
  q_lower: [-3.11017672705, -2.059, -3.11017672705, -3.11017672705, -1.69297, -3.11017672705]
  q_upper: [3.11017672705, 2.0944, 0.19198, 3.11017672705, 3.11017672705, 3.11017672705]
  qd_max: null   # the URDF's 3.14 rad/s, as in the authors' URDF (velocity="3.14")
  # Home: nozzle pointing straight down (q2 + q3 + q5 = 0), its tip 0.146 m above the floor and
  # 0.24 m ahead of the outline's front face (chosen here: clear of the base and of fresh layers,
  # elbow up; FK with the mount and tool below).
  q_home: [0.0, 0.3, -0.9, 0.0, 0.6, 0.0]

base:
  link: mobile_base
  # Paper Sec. III-A: 0.8 m x 0.62 m x 0.3 m, about 20 kg. The box sits on the floor (z in [0, 0.3]).
  size_m: [0.8, 0.62, 0.3]
  mass_kg: 20.0
  # Chosen here: a conservative mecanum base limit, 15x the 3 cm/s print speed (paper Sec. VI),
  # which leaves the MPC room to correct while printing.
  v_max_mps: [0.5, 0.5]
  omega_max_radps: 1.0
  # The collision body ends ahead of the base centre and the arm stands in the front bay over the
  # chassis' bottom plate (as_description/urdf/base/chasis.macro.xacro: the body box is
  # base_link_dx - 0.25 = 0.47 m long centred at x = -0.125, so its front face is at x = 0.11 m;
  # the plate below spans the whole 0.72 m). Rear: the paper's outline (-0.40 m). Front: 0.08 m,
  # chosen here 3 cm behind the authors' 0.11 m, because their box overlaps the xArm's round foot
  # (9.3 cm behind the arm's origin at x = 0.175 m) and armstone checks the arm against it. The
  # bottom plate in the bay (top at z = 0.13 m) is not modelled; the planner's footprint
  # (size_m plus margins) keeps the nozzle off it.
  body_x_m: [-0.40, 0.08]

mount:
  # base2arm: pose of the xArm's link_base in the base frame (base frame: the outline's centre on
  # the floor, as the authors' base_link_footprint). The authors' description
  # (JuliusSustarevas/ArmStone as_description/robots/as.xacro, arm_xyz =
  # (-0.18500523 + base_link_dx/2, 0, 0.028 - base_link_dz/2) in base_link, with base_link_dx =
  # 0.72, base_link_dz = 0.172 from as_description/urdf/base/chasis.params.xacro and base_link
  # 0.1005 + 0.086 m above the footprint (ground_clearance = 0.012 + 0.025/2 + 0.152/2, and
  # base_link_dz/2, chasis.macro.xacro)): x = 0.17499 m, z = 0.1005 + 0.086 - 0.058 = 0.1285 m.
  # (The stale as.generated.urdf has z = -0.053 in base_link, i.e. 0.1335 m.)
  xyz_m: [0.17499, 0.0, 0.1285]
  rpy_rad: [0.0, 0.0, 0.0]

tool:
  link: nozzle
  # flange2nozzle: the authors' extruder (as.xacro: extruder on xarmlink_eef at z = extruder_h/2,
  # rpy (0, 0, -pi/2); components.macro.xacro: extruder_ee a further extruder_h/2 out, extruder_h =
  # 0.17 m): the tip 0.17 m out along the flange's z, yawed -90 deg (yaw about the nozzle is free
  # in planning and control, so the yaw changes no result; kept to match their frames).
  xyz_m: [0.0, 0.0, 0.17]
  rpy_rad: [0.0, 0.0, -1.5707963267948966]
  nozzle_diameter_m: 0.006   # paper Sec. III-A
  body_radius_m: 0.05        # components.macro.xacro: extruder_r = 0.05 m (their collision cylinder)
  mass_kg: 1.75              # components.macro.xacro: extruder_m = 1.75 kg ("measured jan 16: 751+800")

collision:
  # The xArm's collision OBJs are V-HACD decompositions (2-5 convex parts a link); checking each
  # part's hull is tight, checking the hull of their union (what one mesh gives placo) is not.
  split_convex_parts: true
  samples: 2000          # random configurations used to find pairs in permanent contact
  always_fraction: 0.95  # a pair touching in >= 95 % of them is left out (MoveIt's convention)
  mount_tolerance_m: 0.005
  seed: 0
