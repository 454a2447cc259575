# A wheel-slip burst in layer 0 (issue 18): the base drifts 6 cm sideways in 0.5 s, unseen by the
# wheels. Include under `faults:`.
events:
  - kind: wheel_slip
    layer: 0
    t_s: 60
    duration_s: 0.5   # chosen here: a wet patch crossed at print speed
    size_m: 0.06      # chosen here: a drift of centimetres, beyond the feasible region's typical 3-17 cm half-width
    direction_rad: 1.5708   # world +y
