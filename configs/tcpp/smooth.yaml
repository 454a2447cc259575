# Shortcut, relax and time-stamping (paper Sec. IV-A, IV-B), stage `smooth`: every key at its
# default, each documented with its source in armstone/plan/smoothing.py (`armstone stages smooth`):
# one random shortcut sweep, relax radius 0.05, m = 15 candidates, ten passes, uniform in the 4-ball
# with Eq. 5's s term (Sec. IV-A's text), the MPC's 30 Hz (Sec. III-B), the planner's distance
# weights (TCPPBasic +RRT/Node.m). Set a key here only to depart from them.
{}
