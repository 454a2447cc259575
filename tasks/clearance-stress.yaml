# The clearance stress task (issue 17): smoke's band with its outside and inside corner, shorter, and
# the nozzle path only 2 mm over each layer instead of the paper's 1 cm. The plant's arm sags up to
# about 4 mm at full stretch (paper Sec. V) and jitters by up to about 2 mm, which the MPC's
# kinematic model does not see: on smoke the nozzle came 5.6 mm below its path at worst (10 mm lift,
# 4.4 mm least clearance), so here it digs into the bead unless the controller keeps it off.
name: clearance-stress
source:
  kind: parametric
  layers: 2
  outline:
    kind: polyline
    points_m: [[-0.3, -0.2], [0.3, -0.2], [0.3, 0.1]]   # an outside and an inside corner in one turn
  pattern:
    kind: cross_hatch
    width_m: 6 cm
    pitch_m: 1 cm
    tilt_rad: 15 deg
    alternate: true
    corner_radius_m: 33 mm
bead_width_m: 6 mm
layer_height_m: 6 mm
lift_m: 2 mm              # chosen here: low enough that the plant's sag and jitter reach the bead
speed_mps: 3 cm/s
spacing_m: 2.5 mm
