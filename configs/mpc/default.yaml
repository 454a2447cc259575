# The whole-body MPC with the paper's weights (Sec. III-B, IV-B, V): every key at its default, each
# documented with its source in armstone/control/settings.py MPCSettings (`armstone stages
# simulate`): hybrid mode (Sec. VI-A), T = 4 s (Sec. III-B), C_ee and u^T R u weights of Sec. V,
# Eq. 4's barrier, Eq. 8's sigma = 25, Q_b by mode (20 quadratic, 2 hybrid, Sec. VI-A), the
# banded real-time-iteration solver and the 0.1 m give-up bound of Fig. 9. Pick a base-reference
# mode by merging one of quadratic.yaml, barrier.yaml, hybrid.yaml after this file; set a key
# here only to depart from the defaults.
{}
