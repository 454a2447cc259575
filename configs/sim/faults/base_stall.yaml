# The base held for 4 s (a cable under a wheel) in layer 0 (issue 18). Include under `faults:`.
events:
  - kind: base_stall
    layer: 0
    t_s: 60
    duration_s: 4    # chosen here: at 3 cm/s the reference runs 12 cm ahead, past the region's few cm
