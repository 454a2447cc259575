# The `paper` preset of the smooth stage: shortcut and relax as the authors' code does them
# (JuliusSustarevas/TCPPBasic +RRT/teb_like_smooth.m, entry_point.m). Used by
# pipelines/bowtie-paper.yaml; every other value is configs/tcpp/smooth.yaml's.
seed: 0
shortcut_passes: 20           # TCPPBasic +RRT/entry_point.m: RRT.skip_smooth(rrt, path, 20) (the paper: one sweep)
relax_radius: 0.05            # Sec. IV-A; teb_like_smooth.m: randn() * 0.05 on x, y, theta
relax_samples: 15             # m (Sec. IV-A)
relax_passes: 10              # Sec. IV-A
relax_sampling: gaussian_gap  # teb_like_smooth.m sample_better_node: s* = s_{i-1} + rand() (s_{i+1} - s_{i-1})
relax_s_in_cost: false        # teb_like_smooth.m get_costs: d = sqrt(dist^2 - w_s ds^2)
rate_hz: 30                   # the MPC's rate (Sec. III-B)
# Eq. 5's distance, as the planner's: square roots of the authors' (1, 1, 0.3, 0.3, 0.1) in this
# norm give their sqrt(sum w d^2) (TCPPBasic +RRT/Node.m)
distance_weights: [1.0, 1.0, 0.5477225575051661, 0.5477225575051661, 0.31622776601683794]
clearance_step_m: 0.2
clearance_max_m: 0.3
plot: true
plot_dpi: 120
