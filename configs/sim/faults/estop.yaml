# The e-stop pressed for 3 s a minute into layer 0 (issue 18). Include under `faults:`; the
# detection and recovery blocks keep their defaults (armstone/sim/fault_detect.py, recovery.py;
# `armstone stages simulate` lists each with its source).
events:
  - kind: estop
    layer: 0
    t_s: 60          # chosen here: well into the layer, past its first corner of infill
    duration_s: 3    # chosen here: someone presses it and lets go
