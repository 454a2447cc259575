# Table I's claims judged over seeds (paper Sec. VI-A; issue 13): layers 1-3 of the bowtie in each
# base-reference mode (quadratic C_b with Q_b = 20, the barrier B_b alone, hybrid C_b with Q_b = 2
# plus B_b), each simulated with five seeds of the simulator's error draws (sag, jitter, tracking
# noise, friction: simulate.seed). The plan is the same for all (tcpp.seed as in bowtie.yaml), so
# everything up to the regions is shared with bowtie.yaml through the store, and the hybrid seed-0
# layers are bowtie.yaml's (simulate's per-layer memo hands them over).
# The report pairs the modes by seed and gives each claim the mean difference over seeds with its
# 95 % t interval, decided against the band its claims entry states (armstone/evaluate/paper_table1.json).
# Five seeds, chosen here: with n seeds the interval's half-width is t(0.975, n-1) sd / sqrt(n);
# t is 12.7 at two seeds, 4.30 at three and 2.78 at five, so five is the fewest that can decide a
# gap of about the seeds' own spread. 45 layer simulations: about 13 min on 2 cores.
#   armstone pipeline run table1-seeds
name: table1-seeds
description: Table I's three base-reference modes on bowtie layers 1-3, five simulator seeds each; claims with 95 % intervals
stages:
  task:
    uses: slice
    config: tasks/bowtie.yaml
  robot:
    uses: robot
    config: configs/robot/armstone-legacy.yaml   # as bowtie.yaml (its header says why)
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
  sim-quadratic-s0:
    uses: simulate
    inputs: {task: task, robot: robot, smooth: smooth, regions: regions}
    config:
      - configs/sim/default.yaml
      - {include: configs/mpc/default.yaml, at: mpc}
      - {include: configs/mpc/quadratic.yaml, at: mpc}
      - {include: configs/sim/localisation/external.yaml, at: localisation}
      - {layers: [0, 1, 2], seed: 0}
  sim-quadratic-s1:
    uses: simulate
    inputs: {task: task, robot: robot, smooth: smooth, regions: regions}
    config:
      - configs/sim/default.yaml
      - {include: configs/mpc/default.yaml, at: mpc}
      - {include: configs/mpc/quadratic.yaml, at: mpc}
      - {include: configs/sim/localisation/external.yaml, at: localisation}
      - {layers: [0, 1, 2], seed: 1}
  sim-quadratic-s2:
    uses: simulate
    inputs: {task: task, robot: robot, smooth: smooth, regions: regions}
    config:
      - configs/sim/default.yaml
      - {include: configs/mpc/default.yaml, at: mpc}
      - {include: configs/mpc/quadratic.yaml, at: mpc}
      - {include: configs/sim/localisation/external.yaml, at: localisation}
      - {layers: [0, 1, 2], seed: 2}
  sim-quadratic-s3:
    uses: simulate
    inputs: {task: task, robot: robot, smooth: smooth, regions: regions}
    config:
      - configs/sim/default.yaml
      - {include: configs/mpc/default.yaml, at: mpc}
      - {include: configs/mpc/quadratic.yaml, at: mpc}
      - {include: configs/sim/localisation/external.yaml, at: localisation}
      - {layers: [0, 1, 2], seed: 3}
  sim-quadratic-s4:
    uses: simulate
    inputs: {task: task, robot: robot, smooth: smooth, regions: regions}
    config:
      - configs/sim/default.yaml
      - {include: configs/mpc/default.yaml, at: mpc}
      - {include: configs/mpc/quadratic.yaml, at: mpc}
      - {include: configs/sim/localisation/external.yaml, at: localisation}
      - {layers: [0, 1, 2], seed: 4}
  sim-barrier-s0:
    uses: simulate
    inputs: {task: task, robot: robot, smooth: smooth, regions: regions}
    config:
      - configs/sim/default.yaml
      - {include: configs/mpc/default.yaml, at: mpc}
      - {include: configs/mpc/barrier.yaml, at: mpc}
      - {include: configs/sim/localisation/external.yaml, at: localisation}
      - {layers: [0, 1, 2], seed: 0}
  sim-barrier-s1:
    uses: simulate
    inputs: {task: task, robot: robot, smooth: smooth, regions: regions}
    config:
      - configs/sim/default.yaml
      - {include: configs/mpc/default.yaml, at: mpc}
      - {include: configs/mpc/barrier.yaml, at: mpc}
      - {include: configs/sim/localisation/external.yaml, at: localisation}
      - {layers: [0, 1, 2], seed: 1}
  sim-barrier-s2:
    uses: simulate
    inputs: {task: task, robot: robot, smooth: smooth, regions: regions}
    config:
      - configs/sim/default.yaml
      - {include: configs/mpc/default.yaml, at: mpc}
      - {include: configs/mpc/barrier.yaml, at: mpc}
      - {include: configs/sim/localisation/external.yaml, at: localisation}
      - {layers: [0, 1, 2], seed: 2}
  sim-barrier-s3:
    uses: simulate
    inputs: {task: task, robot: robot, smooth: smooth, regions: regions}
    config:
      - configs/sim/default.yaml
      - {include: configs/mpc/default.yaml, at: mpc}
      - {include: configs/mpc/barrier.yaml, at: mpc}
      - {include: configs/sim/localisation/external.yaml, at: localisation}
      - {layers: [0, 1, 2], seed: 3}
  sim-barrier-s4:
    uses: simulate
    inputs: {task: task, robot: robot, smooth: smooth, regions: regions}
    config:
      - configs/sim/default.yaml
      - {include: configs/mpc/default.yaml, at: mpc}
      - {include: configs/mpc/barrier.yaml, at: mpc}
      - {include: configs/sim/localisation/external.yaml, at: localisation}
      - {layers: [0, 1, 2], seed: 4}
  sim-hybrid-s0:
    uses: simulate
    inputs: {task: task, robot: robot, smooth: smooth, regions: regions}
    config:
      - configs/sim/default.yaml
      - {include: configs/mpc/default.yaml, at: mpc}
      - {include: configs/mpc/hybrid.yaml, at: mpc}
      - {include: configs/sim/localisation/external.yaml, at: localisation}
      - {layers: [0, 1, 2], seed: 0}
  sim-hybrid-s1:
    uses: simulate
    inputs: {task: task, robot: robot, smooth: smooth, regions: regions}
    config:
      - configs/sim/default.yaml
      - {include: configs/mpc/default.yaml, at: mpc}
      - {include: configs/mpc/hybrid.yaml, at: mpc}
      - {include: configs/sim/localisation/external.yaml, at: localisation}
      - {layers: [0, 1, 2], seed: 1}
  sim-hybrid-s2:
    uses: simulate
    inputs: {task: task, robot: robot, smooth: smooth, regions: regions}
    config:
      - configs/sim/default.yaml
      - {include: configs/mpc/default.yaml, at: mpc}
      - {include: configs/mpc/hybrid.yaml, at: mpc}
      - {include: configs/sim/localisation/external.yaml, at: localisation}
      - {layers: [0, 1, 2], seed: 2}
  sim-hybrid-s3:
    uses: simulate
    inputs: {task: task, robot: robot, smooth: smooth, regions: regions}
    config:
      - configs/sim/default.yaml
      - {include: configs/mpc/default.yaml, at: mpc}
      - {include: configs/mpc/hybrid.yaml, at: mpc}
      - {include: configs/sim/localisation/external.yaml, at: localisation}
      - {layers: [0, 1, 2], seed: 3}
  sim-hybrid-s4:
    uses: simulate
    inputs: {task: task, robot: robot, smooth: smooth, regions: regions}
    config:
      - configs/sim/default.yaml
      - {include: configs/mpc/default.yaml, at: mpc}
      - {include: configs/mpc/hybrid.yaml, at: mpc}
      - {include: configs/sim/localisation/external.yaml, at: localisation}
      - {layers: [0, 1, 2], seed: 4}
  eval-quadratic-s0:
    uses: evaluate
    inputs: {task: task, simulate: sim-quadratic-s0, regions: regions, smooth: smooth}
  eval-quadratic-s1:
    uses: evaluate
    inputs: {task: task, simulate: sim-quadratic-s1, regions: regions, smooth: smooth}
  eval-quadratic-s2:
    uses: evaluate
    inputs: {task: task, simulate: sim-quadratic-s2, regions: regions, smooth: smooth}
  eval-quadratic-s3:
    uses: evaluate
    inputs: {task: task, simulate: sim-quadratic-s3, regions: regions, smooth: smooth}
  eval-quadratic-s4:
    uses: evaluate
    inputs: {task: task, simulate: sim-quadratic-s4, regions: regions, smooth: smooth}
  eval-barrier-s0:
    uses: evaluate
    inputs: {task: task, simulate: sim-barrier-s0, regions: regions, smooth: smooth}
  eval-barrier-s1:
    uses: evaluate
    inputs: {task: task, simulate: sim-barrier-s1, regions: regions, smooth: smooth}
  eval-barrier-s2:
    uses: evaluate
    inputs: {task: task, simulate: sim-barrier-s2, regions: regions, smooth: smooth}
  eval-barrier-s3:
    uses: evaluate
    inputs: {task: task, simulate: sim-barrier-s3, regions: regions, smooth: smooth}
  eval-barrier-s4:
    uses: evaluate
    inputs: {task: task, simulate: sim-barrier-s4, regions: regions, smooth: smooth}
  eval-hybrid-s0:
    uses: evaluate
    inputs: {task: task, simulate: sim-hybrid-s0, regions: regions, smooth: smooth}
  eval-hybrid-s1:
    uses: evaluate
    inputs: {task: task, simulate: sim-hybrid-s1, regions: regions, smooth: smooth}
  eval-hybrid-s2:
    uses: evaluate
    inputs: {task: task, simulate: sim-hybrid-s2, regions: regions, smooth: smooth}
  eval-hybrid-s3:
    uses: evaluate
    inputs: {task: task, simulate: sim-hybrid-s3, regions: regions, smooth: smooth}
  eval-hybrid-s4:
    uses: evaluate
    inputs: {task: task, simulate: sim-hybrid-s4, regions: regions, smooth: smooth}
  report:
    uses: report
    inputs:
      evaluations: [eval-quadratic-s0, eval-quadratic-s1, eval-quadratic-s2, eval-quadratic-s3, eval-quadratic-s4, eval-barrier-s0, eval-barrier-s1, eval-barrier-s2, eval-barrier-s3, eval-barrier-s4, eval-hybrid-s0, eval-hybrid-s1, eval-hybrid-s2, eval-hybrid-s3, eval-hybrid-s4]
      simulations: [sim-quadratic-s0, sim-quadratic-s1, sim-quadratic-s2, sim-quadratic-s3, sim-quadratic-s4, sim-barrier-s0, sim-barrier-s1, sim-barrier-s2, sim-barrier-s3, sim-barrier-s4, sim-hybrid-s0, sim-hybrid-s1, sim-hybrid-s2, sim-hybrid-s3, sim-hybrid-s4]
      task: [task]
      tcpp: [plan]
      smooth: [smooth]
      regions: [regions]
