# The bead's width with the extruder's flow fixed and coupled to the nozzle's speed (issue 17), on
# the smoke task (the bowtie's band and infill, two short layers). The extruder
# (armstone/sim/extrusion.py) does not move the robot, so the four simulations are the same closed
# loop and differ only in the flow and the bead it lays: compare layer<L>.bead_width_std_mm and the
# under- and over-extruded shares in the report (or every flow from one run's traces:
# scripts/bead_widths.py RUN/simulate).
name: extrusion-compare
description: smoke with the extruder's flow fixed, coupled to the MPC's planned nozzle speed, to the measured one, and ideally coupled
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
  sim-plan:                        # the default extruder (coupled_plan): smoke.yaml's simulate
    uses: simulate
    inputs: {task: task, robot: robot, smooth: smooth, regions: regions}
    config:
      - configs/sim/default.yaml
      - {include: configs/mpc/default.yaml, at: mpc}
      - {include: configs/mpc/hybrid.yaml, at: mpc}
      - {include: configs/sim/localisation/external.yaml, at: localisation}
  sim-coupled:
    uses: simulate
    inputs: {task: task, robot: robot, smooth: smooth, regions: regions}
    config:
      - configs/sim/default.yaml
      - {include: configs/mpc/default.yaml, at: mpc}
      - {include: configs/mpc/hybrid.yaml, at: mpc}
      - {include: configs/sim/localisation/external.yaml, at: localisation}
      - {log: {mcap: false}, extruder: {flow: coupled}}
  sim-fixed:
    uses: simulate
    inputs: {task: task, robot: robot, smooth: smooth, regions: regions}
    config:
      - configs/sim/default.yaml
      - {include: configs/mpc/default.yaml, at: mpc}
      - {include: configs/mpc/hybrid.yaml, at: mpc}
      - {include: configs/sim/localisation/external.yaml, at: localisation}
      - {log: {mcap: false}, extruder: {flow: fixed}}
  sim-ideal:
    uses: simulate
    inputs: {task: task, robot: robot, smooth: smooth, regions: regions}
    config:
      - configs/sim/default.yaml
      - {include: configs/mpc/default.yaml, at: mpc}
      - {include: configs/mpc/hybrid.yaml, at: mpc}
      - {include: configs/sim/localisation/external.yaml, at: localisation}
      - {log: {mcap: false}, extruder: {flow: coupled_ideal}}
  eval-plan:
    uses: evaluate
    inputs: {task: task, simulate: sim-plan, regions: regions, smooth: smooth}
  eval-coupled:
    uses: evaluate
    inputs: {task: task, simulate: sim-coupled, regions: regions, smooth: smooth}
  eval-fixed:
    uses: evaluate
    inputs: {task: task, simulate: sim-fixed, regions: regions, smooth: smooth}
  eval-ideal:
    uses: evaluate
    inputs: {task: task, simulate: sim-ideal, regions: regions, smooth: smooth}
  report:
    uses: report
    inputs:
      evaluations: [eval-plan, eval-coupled, eval-fixed, eval-ideal]
      simulations: [sim-plan, sim-coupled, sim-fixed, sim-ideal]
      task: [task]
      tcpp: [plan]
      smooth: [smooth]
      regions: [regions]
