# Slice the scanned slab of tasks/examples/slab.yaml (the task stage only: a look at the layers,
# their metrics and top.png before planning a print of 1.15 km of bead).
name: slice-slab
description: a decimated 400-triangle scan of a 1.5 m slab, area-filled
stages:
  task:
    uses: slice
    config: tasks/examples/slab.yaml
