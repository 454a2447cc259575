# Reachability map of the Armstone arm (stage irm): every map setting at its default, each
# documented with its source in armstone/reach/build.py MapSettings (`armstone stages irm`):
# 2.5 cm voxels, 32 x 8 = 256 orientations a voxel (all), 25 x 8 = 200 (print: nozzle within
# 15 deg of -z). Only the agreement check departs from its defaults here.
agreement:
  n_points: 500
  ri_bound: 0.4      # the authors' planner (paper Sec. IV-A)
  z_min_m: 0.01
  z_max_m: 0.05
  restarts: 16
  candidate_seeds: 192   # chosen here: finds every collision-free -z solution a 400-seed search finds
