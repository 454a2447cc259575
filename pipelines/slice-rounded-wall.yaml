# Import the PrusaSlicer G-code of tasks/examples/rounded_wall.yaml (the task stage only).
name: slice-rounded-wall
description: a two-layer rounded wall from PrusaSlicer G-code with arcs
stages:
  task:
    uses: slice
    config: tasks/examples/rounded_wall.yaml
