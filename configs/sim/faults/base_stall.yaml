# The base held for 45 s (a cable caught under a wheel until someone frees it) in layer 0
# (issue 18). Include under `faults:`. While the arm can still reach, a stalled base is no fault
# to stop for: the arm makes up for it. On smoke layer 0 the base crawls at 1.4-2.7 mm/s while the
# arm prints the band, so the reference leaves a stalled base behind by more than its region only
# after tens of seconds: from 150 s, about 30 s (regions stage, layer0; the region narrows to
# 1.2 cm on one side near 180 s).
events:
  - kind: base_stall
    layer: 0
    t_s: 150
    duration_s: 45   # chosen here: beyond those 30 s, so the stall is felt
