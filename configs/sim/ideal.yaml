# Every error source off, exact localisation and no delay: what is left is the controller's own error
# (the issue's target: mean < 1 mm, max < 3 mm on the bowtie, no joint limit crossed).
# Merge after default.yaml:  config: [configs/sim/default.yaml, configs/sim/ideal.yaml]
errors:
  friction: {enabled: false}
  slip: {enabled: false}
  drive_lag: {enabled: false}
  sag: {enabled: false}
  jitter: {enabled: false}
localisation:
  kind: external
  external: {noise_std_m: 0.0, noise_std_rad: 0.0}
delay:
  arm_measurement_s: 0.0
  base_measurement_s: {external: 0.0, odometry: 0.0, slam: 0.0}
  compute_s: 0.0
  arm_actuation_s: 0.0
  base_actuation_s: 0.0
