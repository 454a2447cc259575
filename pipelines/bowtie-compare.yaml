# The paper's Table I (Sec. VI-A): layers 1-3 of the bowtie in each base-reference mode
# (quadratic C_b with Q_b = 20, barrier B_b alone, hybrid C_b with Q_b = 2 plus B_b), and layers
# 4-5 in hybrid. Every stage up to the simulator is the same as in bowtie.yaml, so the two
# pipelines share those artifacts through the store; the hybrid simulation is bowtie.yaml's too.
name: bowtie-compare
description: Table I, the three base-reference modes on the bowtie (paper Sec. VI-A)
stages:
  task:
    uses: slice
    config: tasks/bowtie.yaml
  robot:
    uses: robot
    config: configs/robot/armstone-legacy.yaml
  irm:
    uses: irm
    inputs: {robot: robot}
    config: configs/irm/default.yaml
  plan:
    uses: tcpp
    inputs: {task: task, irm: irm, robot: robot}
    config: configs/tcpp/default.yaml
  smooth:
    uses: smooth
    inputs: {tcpp: plan, task: task, irm: irm, robot: robot}
    config: configs/tcpp/smooth.yaml
  regions:
    uses: regions
    inputs: {smooth: smooth, task: task, irm: irm, robot: robot}
    config: configs/tcpp/regions.yaml
  sim-quadratic:
    uses: simulate
    inputs: {task: task, robot: robot, smooth: smooth, regions: regions}
    config:
      - configs/sim/default.yaml
      - {include: configs/mpc/default.yaml, at: mpc}
      - {include: configs/mpc/quadratic.yaml, at: mpc}
      - {include: configs/sim/localisation/external.yaml, at: localisation}
      - {layers: [0, 1, 2]}
  sim-barrier:
    uses: simulate
    inputs: {task: task, robot: robot, smooth: smooth, regions: regions}
    config:
      - configs/sim/default.yaml
      - {include: configs/mpc/default.yaml, at: mpc}
      - {include: configs/mpc/barrier.yaml, at: mpc}
      - {include: configs/sim/localisation/external.yaml, at: localisation}
      - {layers: [0, 1, 2]}
  sim-hybrid:                      # all five layers: the same key as bowtie.yaml's simulate
    uses: simulate
    inputs: {task: task, robot: robot, smooth: smooth, regions: regions}
    config:
      - configs/sim/default.yaml
      - {include: configs/mpc/default.yaml, at: mpc}
      - {include: configs/mpc/hybrid.yaml, at: mpc}
      - {include: configs/sim/localisation/external.yaml, at: localisation}
  eval-quadratic:
    uses: evaluate
    inputs: {task: task, simulate: sim-quadratic, regions: regions, smooth: smooth}
  eval-barrier:
    uses: evaluate
    inputs: {task: task, simulate: sim-barrier, regions: regions, smooth: smooth}
  eval-hybrid:
    uses: evaluate
    inputs: {task: task, simulate: sim-hybrid, regions: regions, smooth: smooth}
  report:
    uses: report
    inputs:
      evaluations: [eval-quadratic, eval-barrier, eval-hybrid]
      simulations: [sim-quadratic, sim-barrier, sim-hybrid]
      task: [task]
      tcpp: [plan]
      smooth: [smooth]
      regions: [regions]
