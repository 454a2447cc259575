# 2-D LiDAR SLAM correcting odometry, Sec. III-C and VI-B, at the defaults (sources in
# armstone/sim/localisation_settings.py): ~3 cm LiDAR error, map-to-odom corrections at 2 Hz that
# jump by centimetres, smoothed by a 5 s moving average. Place under `localisation:`.
kind: slam
