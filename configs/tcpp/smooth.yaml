# Shortcut, relax and time-stamping (paper Sec. IV-A, IV-B), stage `smooth`. Every value repeats the
# stage's default; `armstone stages smooth` gives each key's unit and source.
seed: 0
shortcut_passes: 1            # one random sweep (Sec. IV-A)
relax_radius: 0.05            # Sec. IV-A
relax_samples: 15             # m (Sec. IV-A)
relax_passes: 10              # Sec. IV-A
relax_sampling: ball          # uniform in the 4-ball, s* between the neighbours (Sec. IV-A's text)
relax_s_in_cost: true         # Eq. 5's dist with its s term (the authors' code drops it)
rate_hz: 30                   # the MPC's rate (Sec. III-B)
# Eq. 5's distance, as the planner's: square roots of the authors' (1, 1, 0.3, 0.3, 0.1) in this
# norm give their sqrt(sum w d^2) (TCPPBasic +RRT/Node.m)
distance_weights: [1.0, 1.0, 0.5477225575051661, 0.5477225575051661, 0.31622776601683794]
clearance_step_m: 0.2
clearance_max_m: 0.3
plot: true
plot_dpi: 120
