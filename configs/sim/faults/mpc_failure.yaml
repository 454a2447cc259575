# A forced MPC failure in layer 0 (issue 18): every solve fails for 1 s. Include under `faults:`.
events:
  - kind: mpc_failure
    layer: 0
    t_s: 178
    duration_s: 1
