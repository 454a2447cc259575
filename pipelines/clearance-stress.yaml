# The MPC's clearance to the print, on and off (issue 17): tasks/clearance-stress.yaml rides the
# nozzle 2 mm over each layer, less than the plant's sag plus jitter. With mpc.print_clearance off
# the nozzle enters the bead (simulate-off's print_penetration_max_mm > 0); with it on (the
# default) it does not (simulate's is 0). Planning is smoke's (coarse map), so the upstream stages
# are cheap and shared with pipelines/smoke.yaml where their configs agree.
name: clearance-stress
description: a low-lift task with the MPC's print clearance on and off
stages:
  task:
    uses: slice
    config: tasks/clearance-stress.yaml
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
  simulate:
    uses: simulate
    inputs: {task: task, robot: robot, smooth: smooth, regions: regions}
    config:
      - configs/sim/default.yaml
      - {include: configs/mpc/default.yaml, at: mpc}
      - {include: configs/mpc/hybrid.yaml, at: mpc}
      - {include: configs/sim/localisation/external.yaml, at: localisation}
      - {log: {mcap: false}}
    require: ["layer*.print_penetration_max_mm == 0"]
  simulate-off:
    uses: simulate
    inputs: {task: task, robot: robot, smooth: smooth, regions: regions}
    config:
      - configs/sim/default.yaml
      - {include: configs/mpc/default.yaml, at: mpc}
      - {include: configs/mpc/hybrid.yaml, at: mpc}
      - {include: configs/sim/localisation/external.yaml, at: localisation}
      - {log: {mcap: false}, mpc: {print_clearance: false}}
  evaluate:
    uses: evaluate
    inputs: {task: task, simulate: simulate, regions: regions, smooth: smooth}
  evaluate-off:
    uses: evaluate
    inputs: {task: task, simulate: simulate-off, regions: regions, smooth: smooth}
  report:
    uses: report
    inputs:
      evaluations: [evaluate, evaluate-off]
      simulations: [simulate, simulate-off]
      task: [task]
      tcpp: [plan]
      smooth: [smooth]
      regions: [regions]
