# The bowtie planned and controlled with the `paper` preset beside bowtie.yaml's defaults, in one
# report (issue 13): the authors' distance norm, relax as TCPPBasic does it, their footprint margins
# and probes on the perimeter check, symmetric regions at RI 0.3 and Eq. 8's abs form
# (configs/tcpp/paper.yaml, smooth-paper.yaml, regions-paper.yaml, configs/mpc/paper.yaml say where
# each number comes from). Task, robot, map and simulator settings are bowtie.yaml's, so the
# *-default stages are the main job's artifacts (the same keys: tests/integration/test_pipeline_families.py)
# and only the preset differs between the two runs.
# Robot: configs/robot/armstone-legacy.yaml, as bowtie.yaml. With the authors' mount
# (configs/robot/armstone.yaml, the arm 0.175 m ahead) and these margins TCPP cannot plan layer 2
# of this bowtie: at s = 9.39 m every one of the 2,120 sampled base poses that reach the print point
# stands on material printed before it (measured; the bowtie's outline is a reconstruction, see
# tasks/bowtie.yaml, and its knot is deeper than the base can reach into from outside the band).
#   armstone pipeline run bowtie-paper
name: bowtie-paper
description: the bowtie with the paper preset (the authors' distance, relax, footprint margins, symmetric regions with RI 0.3, Eq. 8's abs form) beside the default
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
  # bowtie.yaml's chain (cached from the main job)
  plan-default:
    uses: tcpp
    inputs: {task: task, irm: irm, robot: robot}
    config: configs/tcpp/default.yaml
  smooth-default:
    uses: smooth
    inputs: {tcpp: plan-default, task: task, irm: irm, robot: robot}
    config: configs/tcpp/smooth.yaml
  regions-default:
    uses: regions
    inputs: {smooth: smooth-default, task: task, irm: irm, robot: robot}
    config: configs/tcpp/regions.yaml
  sim-default:
    uses: simulate
    inputs: {task: task, robot: robot, smooth: smooth-default, regions: regions-default}
    config:
      - configs/sim/default.yaml
      - {include: configs/mpc/default.yaml, at: mpc}
      - {include: configs/mpc/hybrid.yaml, at: mpc}
      - {include: configs/sim/localisation/external.yaml, at: localisation}
  eval-default:
    uses: evaluate
    inputs: {task: task, simulate: sim-default, regions: regions-default, smooth: smooth-default}
  # the paper preset
  plan-paper:
    uses: tcpp
    inputs: {task: task, irm: irm, robot: robot}
    config: configs/tcpp/paper.yaml
  smooth-paper:
    uses: smooth
    inputs: {tcpp: plan-paper, task: task, irm: irm, robot: robot}
    config: configs/tcpp/smooth-paper.yaml
  regions-paper:
    uses: regions
    inputs: {smooth: smooth-paper, task: task, irm: irm, robot: robot}
    config: configs/tcpp/regions-paper.yaml
  sim-paper:
    uses: simulate
    inputs: {task: task, robot: robot, smooth: smooth-paper, regions: regions-paper}
    config:
      - configs/sim/default.yaml
      - {include: configs/mpc/default.yaml, at: mpc}
      - {include: configs/mpc/hybrid.yaml, at: mpc}
      - {include: configs/mpc/paper.yaml, at: mpc}
      - {include: configs/sim/localisation/external.yaml, at: localisation}
    # A diverged layer is still simulated, evaluated and reported; then the run exits 3.
    require: ["layer*.diverged == 0"]
  eval-paper:
    uses: evaluate
    inputs: {task: task, simulate: sim-paper, regions: regions-paper, smooth: smooth-paper}
  report:
    uses: report
    inputs:
      evaluations: [eval-default, eval-paper]
      simulations: [sim-default, sim-paper]
      task: [task]
      tcpp: [plan-default, plan-paper]
      smooth: [smooth-default, smooth-paper]
      regions: [regions-default, regions-paper]
