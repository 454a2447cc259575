# The CI smoke pipeline's map: 5 cm voxels (the anchors' resolution), fewer seeds, a short check.
# Every other map setting is the default map's (armstone/reach/build.py MapSettings).
resolution_m: 0.05
forward_samples: 60000
seeds_per_target: 4
random_seeds_per_target: 4
chunks: 6
agreement:
  n_points: 100
  candidate_seeds: 192    # as the default map
