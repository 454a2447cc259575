# The main job (paper Sec. VI-A): the five-layer bowtie printed in hybrid mode (C_b with Q_b = 2
# plus the region barrier B_b) with external tracking (OptiTrack), every hardware error source on.
# From the print task to the report: slice, robot, IRM, TCPP, smooth and relax, regions,
# closed-loop MPC simulation, ICP evaluation, report.
# Robot: configs/robot/armstone-legacy.yaml (the arm 0.50 m ahead of the base centre, a 12 cm tool),
# not the authors' geometry in configs/robot/armstone.yaml (issue 13). With the authors' mount the arm
# reaches about 0.5 m beyond the base's front face instead of about 0.85 m, and TCPP cannot plan
# layer 2 of this bowtie under armstone's whole-rectangle footprint check (at the knot, s = 16.4 m,
# 4 to 7 valid base poses of 4096 sampled; measured on issue 13's branch). The authors' planner
# checks only the perimeter of its 0.95 x 0.77 m box (TCPPBasic Scene.m isInCollision), so their
# base may straddle printed lines; until armstone has that check, the main job keeps the legacy
# mount, on which every layer plans, prints in one arm branch and completes.
name: bowtie
description: five-layer bowtie, hybrid mode, external tracking (paper Sec. VI-A, Table I)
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
