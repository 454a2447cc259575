# Faults mid-print on the smoke task (issue 18): each fault kind once, in layer 0, detected,
# recovered by re-planning the rest of the layer from where the robot is, evaluated, and tabled in
# the report (fault, detected after, re-plan time, seam, EE error before and after, completed).
# Every stage up to regions is smoke.yaml's (the same keys: shared through the store). The fault
# files are configs/sim/faults/<kind>.yaml; detection and recovery keep their defaults. Each
# simulation must have recovered from its fault with no extrusion out of the region, and each
# evaluation must find the layer complete with at least 99 % of its path covered (issue 18).
name: faults
description: each fault kind once on smoke layer 0, detected and recovered (issue 18)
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
  sim-base-stall:
    uses: simulate
    inputs: {task: task, robot: robot, smooth: smooth, regions: regions, irm: irm}
    config:
      - configs/sim/default.yaml
      - {include: configs/mpc/default.yaml, at: mpc}
      - {include: configs/mpc/hybrid.yaml, at: mpc}
      - {include: configs/sim/localisation/external.yaml, at: localisation}
      - {include: configs/sim/faults/base_stall.yaml, at: faults}
      - {layers: [0]}
    require: ["layer0.recoveries >= 1", "layer0.extruding_outside_region_share == 0"]
  sim-wheel-slip:
    uses: simulate
    inputs: {task: task, robot: robot, smooth: smooth, regions: regions, irm: irm}
    config:
      - configs/sim/default.yaml
      - {include: configs/mpc/default.yaml, at: mpc}
      - {include: configs/mpc/hybrid.yaml, at: mpc}
      - {include: configs/sim/localisation/external.yaml, at: localisation}
      - {include: configs/sim/faults/wheel_slip.yaml, at: faults}
      - {layers: [0]}
    require: ["layer0.recoveries >= 1", "layer0.extruding_outside_region_share == 0"]
  sim-loc-jump:
    uses: simulate
    inputs: {task: task, robot: robot, smooth: smooth, regions: regions, irm: irm}
    config:
      - configs/sim/default.yaml
      - {include: configs/mpc/default.yaml, at: mpc}
      - {include: configs/mpc/hybrid.yaml, at: mpc}
      - {include: configs/sim/localisation/external.yaml, at: localisation}
      - {include: configs/sim/faults/loc_jump.yaml, at: faults}
      - {layers: [0]}
    require: ["layer0.recoveries >= 1", "layer0.extruding_outside_region_share == 0"]
  sim-loc-dropout:
    uses: simulate
    inputs: {task: task, robot: robot, smooth: smooth, regions: regions, irm: irm}
    config:
      - configs/sim/default.yaml
      - {include: configs/mpc/default.yaml, at: mpc}
      - {include: configs/mpc/hybrid.yaml, at: mpc}
      - {include: configs/sim/localisation/external.yaml, at: localisation}
      - {include: configs/sim/faults/loc_dropout.yaml, at: faults}
      - {layers: [0]}
    require: ["layer0.recoveries >= 1", "layer0.extruding_outside_region_share == 0"]
  sim-estop:
    uses: simulate
    inputs: {task: task, robot: robot, smooth: smooth, regions: regions, irm: irm}
    config:
      - configs/sim/default.yaml
      - {include: configs/mpc/default.yaml, at: mpc}
      - {include: configs/mpc/hybrid.yaml, at: mpc}
      - {include: configs/sim/localisation/external.yaml, at: localisation}
      - {include: configs/sim/faults/estop.yaml, at: faults}
      - {layers: [0]}
    require: ["layer0.recoveries >= 1", "layer0.extruding_outside_region_share == 0"]
  sim-mpc-failure:
    uses: simulate
    inputs: {task: task, robot: robot, smooth: smooth, regions: regions, irm: irm}
    config:
      - configs/sim/default.yaml
      - {include: configs/mpc/default.yaml, at: mpc}
      - {include: configs/mpc/hybrid.yaml, at: mpc}
      - {include: configs/sim/localisation/external.yaml, at: localisation}
      - {include: configs/sim/faults/mpc_failure.yaml, at: faults}
      - {layers: [0]}
    require: ["layer0.recoveries >= 1", "layer0.extruding_outside_region_share == 0"]
  eval-base-stall:
    uses: evaluate
    inputs: {task: task, simulate: sim-base-stall, regions: regions, smooth: smooth}
    require: ["layer0.complete == 1", "layer0.s_covered_share >= 0.99"]
  eval-wheel-slip:
    uses: evaluate
    inputs: {task: task, simulate: sim-wheel-slip, regions: regions, smooth: smooth}
    require: ["layer0.complete == 1", "layer0.s_covered_share >= 0.99"]
  eval-loc-jump:
    uses: evaluate
    inputs: {task: task, simulate: sim-loc-jump, regions: regions, smooth: smooth}
    require: ["layer0.complete == 1", "layer0.s_covered_share >= 0.99"]
  eval-loc-dropout:
    uses: evaluate
    inputs: {task: task, simulate: sim-loc-dropout, regions: regions, smooth: smooth}
    require: ["layer0.complete == 1", "layer0.s_covered_share >= 0.99"]
  eval-estop:
    uses: evaluate
    inputs: {task: task, simulate: sim-estop, regions: regions, smooth: smooth}
    require: ["layer0.complete == 1", "layer0.s_covered_share >= 0.99"]
  eval-mpc-failure:
    uses: evaluate
    inputs: {task: task, simulate: sim-mpc-failure, regions: regions, smooth: smooth}
    require: ["layer0.complete == 1", "layer0.s_covered_share >= 0.99"]
  report:
    uses: report
    inputs:
      evaluations: [eval-base-stall, eval-wheel-slip, eval-loc-jump, eval-loc-dropout, eval-estop, eval-mpc-failure]
      simulations: [sim-base-stall, sim-wheel-slip, sim-loc-jump, sim-loc-dropout, sim-estop, sim-mpc-failure]
      task: [task]
      tcpp: [plan]
      smooth: [smooth]
      regions: [regions]
