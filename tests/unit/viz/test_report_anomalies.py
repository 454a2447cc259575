"""The anomalies list: a layer far from its run's others, joint-limit hits, region violations, divergence."""

from __future__ import annotations

import copy

import pytest
from _reportviews import run_view, task_paths

from armstone.viz.report_anomalies import anomalies_section, find_anomalies


@pytest.fixture(scope="module")
def run():
    paths = task_paths(3)
    return run_view("hybrid", "external", paths, lag_s=0.2, noise_m=0.0005, seed=2, colour="#009E73")


def _with(run, layer: int, **metrics):
    r = copy.deepcopy(run)
    for lv in r.layers.values():
        lv.metrics.update(base_dev_mean_m=0.01, base_dev_max_m=0.02, ee_mean_mm=1.0, ee_max_mm=3.0,
                          region_outside_share=0.0)
    r.layers[layer].metrics.update(metrics)
    return r


def test_a_quiet_run_has_none(run):
    assert find_anomalies([_with(run, 0)], {}, 2.0) == []
    assert "None found" in anomalies_section([], 2.0)


def test_a_layer_far_from_the_others_is_listed_with_its_numbers(run):
    r = _with(run, 2, base_dev_mean_m=0.05)  # layer 3's base sawtooth: 5x the others
    (a,) = find_anomalies([r], {}, 2.0)
    assert (a.layer, a.kind) == (3, "outlier") and "mean base deviation 0.05 m, 5.0x the median" in a.text
    assert find_anomalies([_with(run, 2, base_dev_mean_m=0.015)], {}, 2.0) == []  # 1.5x: not far enough


def test_below_the_floor_nothing_stands_out(run):
    r = _with(run, 1, ee_mean_mm=0.3)
    for lv in r.layers.values():
        lv.metrics["ee_mean_mm"] = 0.1
    r.layers[1].metrics["ee_mean_mm"] = 0.4  # 4x, but under half a millimetre
    assert find_anomalies([r], {}, 2.0) == []


def test_joint_limits_regions_and_divergence(run):
    r = _with(run, 1, region_outside_share=0.031, region_excess_max_xy_m=0.012)
    r.layers[0].status = {"status": "diverged", "message": "EE error 0.2 m"}
    sim = {r.layers[2].sim_key: {f"layer{r.layers[2].index}.joint_limit_hits": 4.0}}
    got = {(a.layer, a.kind): a.text for a in find_anomalies([r], sim, 2.0)}
    assert got[(2, "region")] == "outside the feasible region 3.1 % of the time, by up to 12 mm"
    assert got[(3, "joint limit")] == "4 joint-limit hit(s) in the simulation"
    assert "EE error 0.2 m" in got[(1, "diverged")]
    html = anomalies_section(find_anomalies([r], sim, 2.0), 2.0)
    assert html.count("<li>") == 3


def test_penetration_of_the_print_is_listed_and_tabled(run):
    from armstone.viz.report_print_checks import print_checks_section

    r = _with(run, 0)
    lv = r.layers[1]
    key = f"layer{lv.index}."
    sim = {lv.sim_key: {key + "print_clearance_min_mm": -1.25, key + "print_penetration_max_mm": 1.25,
                        key + "print_penetration_share": 0.02, key + "print_clearance_nozzle_min_mm": -1.25,
                        key + "print_clearance_links_min_mm": 50.0}}
    (a,) = find_anomalies([r], sim, 2.0)
    assert (a.layer, a.kind) == (2, "penetration") and "1.25 mm deep" in a.text
    clear = {lv.sim_key: {key + "print_penetration_max_mm": 0.0}}
    assert find_anomalies([r], clear, 2.0) == []
    r.sim_keys, r.sim_configs = [lv.sim_key], [{"mpc": {"print_clearance": False}}]
    html = print_checks_section([r], sim)
    assert "Clearance to the print" in html and "-1.25" in html and "Bead width" not in html
    assert "<td>no</td>" in html.replace('<td class="l">', "<td>")  # the MPC's clearance was off
    assert print_checks_section([r], {}) == ""  # a simulation that did not measure it: no section


def test_bead_widths_get_their_own_table(run):
    from armstone.viz.report_print_checks import print_checks_section

    r = _with(run, 0)
    lv = r.layers[0]
    key = f"layer{lv.index}."
    sim = {lv.sim_key: {key + "print_penetration_max_mm": 0.0, key + "bead_width_mean_mm": 6.02,
                        key + "bead_width_std_mm": 0.461, key + "bead_under_share": 0.003}}
    html = print_checks_section([r], sim)
    assert "Bead width" in html and "0.461" in html and "6.02" in html
