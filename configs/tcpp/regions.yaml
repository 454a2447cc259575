# Feasible regions (paper Sec. IV-B b, Eq. 7), stage `regions`: every key at its default, each
# documented with its source in armstone/plan/regions_settings.py (`armstone stages regions`):
# epsilon 0.03 (Sec. IV-B), the authors' caps 0.25 m and 0.2 rad, extra points every 0.25 m of s,
# each side's own increment (asymmetric), the plan's RI bound (the authors' regions: 0.3, see
# configs/tcpp/regions-paper.yaml). Set a key here only to depart from them.
{}
