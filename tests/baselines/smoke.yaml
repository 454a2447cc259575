# CI baseline of pipelines/smoke.yaml: `armstone metrics check RUN --baseline tests/baselines/smoke.yaml`.
# Written from a run with `armstone metrics baseline` and then edited by hand: each metric's
# direction and tolerance say what counts as a regression. Planning must keep succeeding with no
# contact and RI at or above the 0.4 bound; the controller's EE and ICP errors may not grow by more
# than 15-25 %; the task and map are deterministic. Update values only deliberately:
#   armstone metrics baseline smoke --write tests/baselines/smoke.yaml
# (that command writes every metric of the run with default tolerances: copy the values it writes
# into this curated file, as issue 17 did for the EE and ICP values its clearance term moved.)
pipeline: smoke
metrics:
  task.layers:
    value: 2.0
    direction: equal
  task.total_length_m:
    value: 16.353039
    direction: equal
    rel_tolerance: 0.001
  task.spacing_max_dev_m:
    value: 0.0
    direction: lower
    tolerance: 0.0001
  irm.agreement:
    value: 0.97
    direction: higher
    tolerance: 0.03
  irm.print.fraction_ri_positive:
    value: 0.198797
    direction: equal
    rel_tolerance: 0.05
  plan.layer0.success:
    value: 1.0
    direction: equal
  plan.layer0.contact_states:
    value: 0.0
    direction: lower
  plan.layer0.min_ri:
    value: 0.985
    direction: higher
    tolerance: 0.585
  smooth.layer0.contact_states:
    value: 0.0
    direction: lower
  smooth.layer0.path_length:
    value: 2.685121
    direction: equal
    rel_tolerance: 0.25
  smooth.layer0.min_ri:
    value: 0.555
    direction: higher
    tolerance: 0.155
  regions.layer0.region_mean_rx_m:
    value: 0.173543
    direction: equal
    rel_tolerance: 0.3
  simulate.layer0.diverged:
    value: 0.0
    direction: equal
  simulate.layer0.loop_delay_arm_ms:     # the default delays are on (configs/sim/default.yaml)
    value: 50.0
    direction: equal
  simulate.layer0.loop_delay_base_ms:
    value: 60.0
    direction: equal
  simulate.layer0.branch_share:     # the layer prints in one IK branch class (issue 13)
    value: 1.0
    direction: higher
    tolerance: 0.0
  simulate.layer0.branch_switches:
    value: 0.0
    direction: lower
  simulate.layer0.joint_limit_hits:
    value: 0.0
    direction: lower
  simulate.layer0.base_contact_share:
    value: 0.0
    direction: lower
  simulate.layer0.print_penetration_max_mm:     # the nozzle and links stay out of the print (issue 17)
    value: 0.0
    direction: lower
  simulate.layer0.ee_mean_mm:
    value: 2.924883
    direction: lower
    rel_tolerance: 0.15
  simulate.layer0.ee_max_mm:
    value: 6.347211
    direction: lower
    rel_tolerance: 0.25
  simulate.layer0.outside_region_share:
    value: 0.0
    direction: lower
    tolerance: 0.01
  evaluate.layer0.icp_mm:
    value: 0.786561
    direction: lower
    rel_tolerance: 0.2
  plan.layer1.success:
    value: 1.0
    direction: equal
  plan.layer1.contact_states:
    value: 0.0
    direction: lower
  plan.layer1.min_ri:
    value: 0.555
    direction: higher
    tolerance: 0.155
  smooth.layer1.contact_states:
    value: 0.0
    direction: lower
  smooth.layer1.path_length:
    value: 3.16939
    direction: equal
    rel_tolerance: 0.25
  smooth.layer1.min_ri:
    value: 0.555
    direction: higher
    tolerance: 0.155
  regions.layer1.region_mean_rx_m:
    value: 0.124935
    direction: equal
    rel_tolerance: 0.3
  simulate.layer1.diverged:
    value: 0.0
    direction: equal
  simulate.layer1.branch_share:     # the layer prints in one IK branch class (issue 13)
    value: 1.0
    direction: higher
    tolerance: 0.0
  simulate.layer1.branch_switches:
    value: 0.0
    direction: lower
  simulate.layer1.joint_limit_hits:
    value: 0.0
    direction: lower
  simulate.layer1.base_contact_share:
    value: 0.0
    direction: lower
  simulate.layer1.print_penetration_max_mm:     # the nozzle and links stay out of the print (issue 17)
    value: 0.0
    direction: lower
  simulate.layer1.ee_mean_mm:
    value: 2.486469
    direction: lower
    rel_tolerance: 0.15
  simulate.layer1.ee_max_mm:
    value: 6.384655
    direction: lower
    rel_tolerance: 0.25
  simulate.layer1.outside_region_share:
    value: 0.0
    direction: lower
    tolerance: 0.01
  evaluate.layer1.icp_mm:
    value: 0.705104
    direction: lower
    rel_tolerance: 0.2
  evaluate.ee_mean_mm:
    value: 2.705576
    direction: lower
    rel_tolerance: 0.15
  evaluate.icp_mm:
    value: 0.745814
    direction: lower
    rel_tolerance: 0.2
  evaluate.complete:
    value: 1.0
    direction: equal
