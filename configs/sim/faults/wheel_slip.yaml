# A wheel-slip burst in layer 0 (issue 18): the base drifts 5 cm sideways in 0.5 s, unseen by the
# wheels. Include under `faults:`. At 178 s smoke layer 0's region is 1.2 cm wide towards +y
# (regions stage, layer0); elsewhere its regions are up to the 24 cm cap and the MPC rides out
# such a drift without leaving them.
events:
  - kind: wheel_slip
    layer: 0
    t_s: 178
    duration_s: 0.5         # chosen here: a wet patch crossed at print speed
    size_m: 0.05            # the issue's drift of centimetres
    direction_rad: 1.5708   # world +y
