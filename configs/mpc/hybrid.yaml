# Base reference as C_b plus B_b (paper Sec. IV-B c, VI-A), Eq. 8's sigma at its default 25.
# Q_b = 2 comes with the mode (base_weights: null, the default), so a sweep that sets
# simulate.mpc.mode gets each mode's own Q_b; set base_weights only to depart from the paper.
mode: hybrid
