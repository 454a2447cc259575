# Feasible regions (paper Sec. IV-B b, Eq. 7), stage `regions`. Every value repeats the stage's
# default; `armstone stages regions` gives each key's unit and source.
epsilon_m: 0.03               # Sec. IV-B
epsilon_rad: 0.03             # Sec. IV-B
cap_m: 0.25                   # the authors' cap on r_x, r_y
cap_rad: 0.2                  # the authors' cap on r_theta
extra_spacing_m: 0.25         # also at reference points 0.25 m of s apart; 0 = nodes only (the paper)
shape: asymmetric             # x_ref - r_minus <= x <= x_ref + r_plus; symmetric = Eq. 7's r both sides (the paper)
ri_bound: null                # the plan's 0.4 (the authors' regions: 0.3; configs/tcpp/regions-paper.yaml)
plot: true
plot_dpi: 120
