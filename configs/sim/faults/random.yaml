# An e-stop at a random time in layer 0 (issue 18): the onset is drawn in [30 s, 90 s] from the
# layer's fault stream (the simulate stage's seed and the layer), so the same seed gives the
# same fault. Include under `faults:`.
events:
  - kind: estop
    layer: 0
    t_s: 30
    t_jitter_s: 60
    duration_s: 3
