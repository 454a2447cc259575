# Base reference as the time-varying soft constraint B_b, Eq. 8, sigma = 25 (the default)
# (paper Sec. IV-B b).
mode: barrier
