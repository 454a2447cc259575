# A localisation jump in layer 0 (issue 18): the pose estimate is 5 cm off for 2 s (a wrong
# relocalisation), then right again. Include under `faults:`.
events:
  - kind: loc_jump
    layer: 0
    t_s: 178
    duration_s: 2
    size_m: 0.05      # the issue's "a jump of several centimetres"
    direction_rad: 0.0
