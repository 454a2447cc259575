# The `paper` preset of the smooth stage: shortcut and relax as the authors' code does them
# (JuliusSustarevas/TCPPBasic +RRT/teb_like_smooth.m, entry_point.m). Used by
# pipelines/bowtie-paper.yaml; every other value is the default (configs/tcpp/smooth.yaml), among
# them the relax radius, which the authors' code shares (teb_like_smooth.m: randn() * 0.05 on x, y,
# theta).
shortcut_passes: 20           # TCPPBasic +RRT/entry_point.m: RRT.skip_smooth(rrt, path, 20) (the paper: one sweep)
relax_sampling: gaussian_gap  # teb_like_smooth.m sample_better_node: s* = s_{i-1} + rand() (s_{i+1} - s_{i-1})
relax_s_in_cost: false        # teb_like_smooth.m get_costs: d = sqrt(dist^2 - w_s ds^2)
