# Table I's hybrid-against-quadratic comparison (paper Sec. VI-A) over seeds: layers 1-3 of the
# bowtie, the plan fixed (tcpp.seed as in the pipeline), the simulator's error draws varied.
# One seed's difference between the modes is only meaningful beside the spread over seeds.
#   armstone sweep sweeps/table1-seeds.yaml
pipeline: bowtie
set: ["simulate.layers=[0, 1, 2]"]
product:
  simulate.mpc.mode: [quadratic, hybrid]
  simulate.seed: "0:3"
