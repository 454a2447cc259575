# Latency study (issue "Delay in the loop"): the smoke task with 0-100 ms between sensing and acting,
# with and without the MPC's delay compensation. Each total is half measurement (joints and base
# pose read that old), half actuation (commands reach the arm and the base that late); the compute
# delay is held at 0 so the MPC keeps its 30 Hz rate at every point. Both layers, seed 0.
#   armstone sweep sweeps/latency.yaml
# results.csv: a row per point with these axes, each layer's ee_mean_mm / ee_max_mm / diverged and
# loop_delay_*_ms; plot.png draws EE error against the total delay, a line per compensation.
pipeline: smoke
set:
  - simulate.delay.compute_s=0.0
product:
  simulate.mpc.delay_compensation: [none, predict]
zip:
  simulate.delay.arm_measurement_s: [0.0, 0.01, 0.02, 0.03, 0.04, 0.05]
  simulate.delay.base_measurement_s.external: [0.0, 0.01, 0.02, 0.03, 0.04, 0.05]
  simulate.delay.arm_actuation_s: [0.0, 0.01, 0.02, 0.03, 0.04, 0.05]
  simulate.delay.base_actuation_s: [0.0, 0.01, 0.02, 0.03, 0.04, 0.05]
plot:
  x: simulate.layer0.loop_delay_arm_ms
  series: simulate.mpc.delay_compensation
  metrics: [simulate.layer0.ee_mean_mm, simulate.layer1.ee_mean_mm, simulate.layer0.diverged, simulate.layer1.diverged]
