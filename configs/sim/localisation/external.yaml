# External tracking (OptiTrack), Sec. VI-A, its noise at the defaults (sub-millimetre; sources in
# armstone/sim/localisation_settings.py). Place under `localisation:`:
#   {include: configs/sim/localisation/external.yaml, at: localisation}
kind: external
