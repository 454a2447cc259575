# The `paper` preset of the MPC, on top of configs/mpc/default.yaml and a mode file: Eq. 8's
# region constraint literally, sigma * (r - |e|), which needs symmetric regions
# (configs/tcpp/regions-paper.yaml). Default: two smooth one-sided margins (configs/mpc/default.yaml
# says why).
region_form: abs
