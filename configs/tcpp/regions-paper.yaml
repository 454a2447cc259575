# The `paper` preset of the regions stage: Eq. 7 as the paper writes it and the authors' code
# computes it (JuliusSustarevas/TCPPBasic +RRT/RRT.m, entry_point.m). Used by
# pipelines/bowtie-paper.yaml; every other value is configs/tcpp/regions.yaml's.
epsilon_m: 0.025              # TCPPBasic +RRT/RRT.m basepoints2elipses_global: steps of 0.025 (the paper's text: 0.03)
epsilon_rad: 0.025            # the same 0.025 steps on theta
cap_m: 0.225                  # RRT.m: at most 10 steps, limit 0.025 * (jj - 1) = 0.225
cap_rad: 0.225                # the same loop on theta
extra_spacing_m: 0.0          # at the nodes only (the paper; RRT.m loops over the base poses)
shape: symmetric              # Eq. 7: |x - x_ref| <= r, r the smaller side (RRT.m breaks on either side)
ri_bound: 0.3                 # TCPPBasic +RRT/entry_point.m: scene.iriThreshold = 0.3 before the ellipses
