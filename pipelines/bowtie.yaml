# The main job (paper Sec. VI-A): the five-layer bowtie printed in hybrid mode (C_b with Q_b = 2
# plus the region barrier B_b) with external tracking (OptiTrack), every hardware error source on.
# From the print task to the report: slice, robot, IRM, TCPP, smooth and relax, regions,
# closed-loop MPC simulation, ICP evaluation, report.
name: bowtie
description: five-layer bowtie, hybrid mode, external tracking (paper Sec. VI-A, Table I)
stages:
  task:
    uses: slice
    config: tasks/bowtie.yaml
  robot:
    uses: robot
    config: configs/robot/armstone.yaml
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
  simulate:
    uses: simulate
    inputs: {task: task, robot: robot, smooth: smooth, regions: regions}
    config:
      - configs/sim/default.yaml
      - {include: configs/mpc/default.yaml, at: mpc}
      - {include: configs/mpc/hybrid.yaml, at: mpc}
      - {include: configs/sim/localisation/external.yaml, at: localisation}
    # A diverged layer is still simulated, evaluated and reported; then the run exits 3.
    require: ["layer*.diverged == 0"]
  evaluate:
    uses: evaluate
    inputs: {task: task, simulate: simulate, regions: regions, smooth: smooth}
  report:
    uses: report
    inputs:
      evaluations: [evaluate]
      simulations: [simulate]
      task: [task]
      tcpp: [plan]
      smooth: [smooth]
      regions: [regions]
