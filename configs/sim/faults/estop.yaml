# The e-stop pressed for 3 s at 178 s into layer 0 (issue 18). Include under `faults:`; the
# detection and recovery blocks keep their defaults (armstone/sim/fault_detect.py, recovery.py;
# `armstone stages simulate` lists each with its source).
events:
  - kind: estop
    layer: 0
    t_s: 178         # chosen here: where smoke layer 0's region is narrowest (base_stall.yaml), the spot of every kind
    duration_s: 3    # chosen here: someone presses it and lets go
