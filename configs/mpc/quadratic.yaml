# Base reference as the quadratic tracking cost C_b, Eq. 6 (paper Sec. IV-B a, VI-A).
# Q_b = 20 comes with the mode (base_weights: null, the default), so a sweep that sets
# simulate.mpc.mode gets each mode's own Q_b; set base_weights only to depart from the paper.
mode: quadratic
