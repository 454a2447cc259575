# The print path retimed so the nozzle slows where it turns, against the constant print speed
# (issue 17, item 3's option; armstone/plan/retime.py), on the smoke task. The extruder does not
# move the robot: each flow's bead on either clock comes from the run's traces with
# scripts/bead_widths.py RUN sim-constant and RUN sim-retimed (a retimed trace's fixed flow follows
# the retimed speed). The report names the two runs by their clock.
name: retime-compare
description: smoke at the constant print speed and retimed to slow at turns (simulate.retime)
stages:
  task:
    uses: slice
    config: tasks/smoke.yaml
  robot:
    uses: robot
    config: configs/robot/armstone.yaml
  irm:
    uses: irm
    inputs: {robot: robot}
    config: configs/irm/coarse.yaml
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
  sim-constant:                    # smoke.yaml's simulate
    uses: simulate
    inputs: {task: task, robot: robot, smooth: smooth, regions: regions}
    config:
      - configs/sim/default.yaml
      - {include: configs/mpc/default.yaml, at: mpc}
      - {include: configs/mpc/hybrid.yaml, at: mpc}
      - {include: configs/sim/localisation/external.yaml, at: localisation}
  sim-retimed:
    uses: simulate
    inputs: {task: task, robot: robot, smooth: smooth, regions: regions}
    config:
      - configs/sim/default.yaml
      - {include: configs/mpc/default.yaml, at: mpc}
      - {include: configs/mpc/hybrid.yaml, at: mpc}
      - {include: configs/sim/localisation/external.yaml, at: localisation}
      - {retime: {enabled: true}}
  eval-constant:
    uses: evaluate
    inputs: {task: task, simulate: sim-constant, regions: regions, smooth: smooth}
  eval-retimed:
    uses: evaluate
    inputs: {task: task, simulate: sim-retimed, regions: regions, smooth: smooth}
  report:
    uses: report
    inputs:
      evaluations: [eval-constant, eval-retimed]
      simulations: [sim-constant, sim-retimed]
      task: [task]
      tcpp: [plan]
      smooth: [smooth]
      regions: [regions]
