# pipelines/bowtie.yaml on the robot geometry armstone used before issue 13
# (configs/robot/armstone-legacy.yaml: the arm 0.50 m ahead of the base centre, a 12 cm tool, the
# xArm URDF's limits). With the authors' geometry (configs/robot/armstone.yaml) the arm stands
# 0.225 m behind the base's front face and reaches about 0.5 m beyond it, and layer 2 of this
# bowtie cannot be planned (at the knot, s = 16.4 m: 7 valid base poses of 4096 sampled); this
# variant keeps the comparison with the earlier results possible.
name: bowtie-legacy
description: the bowtie on the pre-issue-13 robot geometry (configs/robot/armstone-legacy.yaml)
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
