# The whole-body MPC with the paper's weights (Sec. III-B, IV-B, V). Every key repeats the
# default of armstone.stages.mpc_config.MPCConfig so the file reads as the full story; see
# `armstone stages simulate` for each key's unit and source. Pick a base-reference mode by
# merging one of quadratic.yaml, barrier.yaml, hybrid.yaml after this file.
mode: hybrid                 # Sec. VI-A (the mode the paper printed with)
horizon_s: 4.0               # Sec. III-B
n_intervals: 30              # chosen here (benchmarks/bench_mpc.py)
dt_first_s: 0.03333333333333333     # chosen here: the 30 Hz update period; later intervals grow geometrically

# C_ee, Eq. 3 (Sec. V)
ee_position_weight: 250.0
ee_roll_pitch_weight: 100.0
ee_yaw_weight: 0.0           # the rotation about the nozzle is free

# u^T R u (Sec. V)
base_input_weight: 10.0
arm_velocity_weight: 0.1

# relaxed log barrier, Eq. 4 (Sec. III-B); joint position and velocity limits
barrier_mu: 0.005
barrier_delta: 0.0001

# base reference (Sec. IV-B, VI-A)
base_weights: null           # Q_b: 20 in quadratic mode, 2 in hybrid mode
region_sigma: 25.0           # Eq. 8
region_form: two_sided       # |e| <= r as two smooth margins (abs: Eq. 8 literally)
region_frame: world          # r_x, r_y along world axes, as Eq. 7 and armstone.plan.regions

# solver: real-time iteration Gauss-Newton
solver: banded               # banded | riccati | qp (all give the same step; banded is fastest)
qp_backend: clarabel
kernels: numba               # compiled kernels (numpy: the tested reference, same results to 1e-9)
update_iterations: 1
reset_iterations: 30
line_search: false           # cold starts always search
line_search_min_step: 0.125
armijo_c: 0.0001
step_tolerance: 1.0e-6

# when to give up (ControlDiverged)
max_ee_error_m: 0.1          # the 0.1 m bound of the SLAM runs, Fig. 9
tracking_window_s: 1.0
max_cost: 1.0e8

# the robot senses and acts late (simulate's delay: block); predict replays the commands sent
delay_compensation: predict  # none | predict
