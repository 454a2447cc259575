# Closed-loop simulation with the paper's hardware error sources on (Sec. II-C, V, VI-B).
# The blocks derived from the domain's settings carry only what differs from their defaults; see
# `armstone stages simulate` for each key's default, unit and source. Nest an MPC block under `mpc:`
# (configs/mpc/*.yaml) and a localisation block under `localisation:` (configs/sim/localisation/).
seed: 0
layers: null              # all layers; the paper's Table I runs [0, 1, 2] per mode and [3, 4] in hybrid
mpc_rate_hz: 30           # Sec. III-B
max_ee_error_m: 0.15      # stop a layer beyond this true EE error (above the 0.1 m of Fig. 9)
q_start: null             # IK onto each layer's first print point
start_ik_seeds: 192       # chosen here: as the irm agreement check (48 missed a branch beside the base)
start_ik_restarts: 16
contact_rate_hz: 10

# errors: friction, slip, drive lag, sag and jitter are on at their defaults, each documented with
# its source in armstone/sim (BreakawayFriction, WheelSlip, DriveLag, ArmSag, JitterParams;
# `armstone stages simulate`): breakaway friction at low base speed (Sec. II-C), odometry drift
# (Sec. VI-B), the wheels' speed loop (50 ms), the EE about 4 mm lower at full stretch and tilted
# with it (Sec. V), the xArm's low-speed jitter (Sec. V).

# drive: at its defaults (armstone/sim DriveLayout): the holonomic controller at 50 Hz (Sec. III-C),
# 152 mm mecanum wheels inside the footprint.

# servo: at its defaults (armstone/sim ServoParams): joint velocities at 100 Hz (Sec. III-C).

# localisation: external tracking by default, OptiTrack for the bowtie runs (Sec. VI-A).

# delay: at its defaults, each documented with its source in armstone/control/delay_settings.py
# (`armstone stages simulate`): sensing to acting in 10 ms ticks (rounded up), the MPC predicting over
# them; one 100 Hz ros_control read of the joints, the base pose's age per localisation (authors'
# base_controllers.yaml, localisation.yaml), 30 ms compute inside the 30 Hz period, one 100 Hz arm
# write, one 50 Hz base-controller cycle: 50 ms joint reading -> arm, 60 ms base pose -> base.

log:
  mcap: true
  csv: true
  transform_rate_hz: 25   # chosen here: /tf every 4th tick, a steady 40 ms (the 3D view's playback; trace.npz keeps 100 Hz)
  plot_rate_hz: 25        # chosen here: /errors every 4th tick, with /tf (metrics and trace.npz keep every tick)
  state_rate_hz: 20       # /state: joints and commands (all 100 Hz commands are in commands.csv)
  scene_rate_hz: 1
  scene_point_spacing_m: 0.005
  compression: zstd
