# pipelines/bowtie.yaml with the `paper` preset: the planner, smoothing, regions and Eq. 8 as the
# paper and the authors' code (JuliusSustarevas/TCPPBasic) have them, where armstone's defaults
# differ (configs/tcpp/paper.yaml, smooth-paper.yaml, regions-paper.yaml, configs/mpc/paper.yaml
# say where each number comes from). Task, robot, map and simulator are the default pipeline's,
# so the two runs share those artifacts and compare in one report:
#   armstone pipeline run bowtie-paper
name: bowtie-paper
description: the bowtie with the paper preset (the authors' distance, relax, footprint margins, symmetric regions with RI 0.3, Eq. 8's abs form)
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
    config: configs/tcpp/paper.yaml
  smooth:
    uses: smooth
    inputs: {tcpp: plan, task: task, irm: irm, robot: robot}
    config: configs/tcpp/smooth-paper.yaml
  regions:
    uses: regions
    inputs: {smooth: smooth, task: task, irm: irm, robot: robot}
    config: configs/tcpp/regions-paper.yaml
  simulate:
    uses: simulate
    inputs: {task: task, robot: robot, smooth: smooth, regions: regions}
    config:
      - configs/sim/default.yaml
      - {include: configs/mpc/default.yaml, at: mpc}
      - {include: configs/mpc/hybrid.yaml, at: mpc}
      - {include: configs/mpc/paper.yaml, at: mpc}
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
