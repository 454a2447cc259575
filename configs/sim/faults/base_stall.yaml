# The base held for 8 s (a cable under a wheel) in layer 0 (issue 18). Include under `faults:`.
# On smoke layer 0 the base crawls at 1.4 mm/s while the arm prints the band, so a stall of
# seconds leaves it inside its region almost everywhere: at 178 s the region on the trailing side
# is 1.2 cm wide (regions stage, layer0), and there the stall is felt.
events:
  - kind: base_stall
    layer: 0
    t_s: 178
    duration_s: 8    # chosen here: long enough to fall behind by more than that 1.2 cm
