# The three base-reference modes of the paper (Sec. IV-B) over four seeds on the smoke pipeline:
# the task, the map and (per seed) the plan run once and are shared by every mode.
#   armstone sweep sweeps/modes.yaml [--executor ray]
pipeline: smoke
product:
  simulate.mpc.mode: [quadratic, barrier, hybrid]
  seed: "0:4"
