# A localisation dropout in layer 0 (issue 18): no pose for 2 s. Include under `faults:`.
events:
  - kind: loc_dropout
    layer: 0
    t_s: 178
    duration_s: 2     # chosen here: a tracking system losing its markers behind the arm
