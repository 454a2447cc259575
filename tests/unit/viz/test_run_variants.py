"""A report's run labels name the print-aware options its simulations differ in (issue 17), Eq. 8's form
and the seed (issue 13)."""

from __future__ import annotations

from armstone.viz.run_variants import default_facets, run_facets, variant_labels


def _cfg(clearance=None, flow=None, extruder=None, retime=None):
    cfg = {"mpc": {"mode": "hybrid"}, "extruder": {}, "retime": {}}
    if clearance is not None:
        cfg["mpc"]["print_clearance"] = clearance
    if flow is not None:
        cfg["extruder"]["flow"] = flow
    if extruder is not None:
        cfg["extruder"]["enabled"] = extruder
    if retime is not None:
        cfg["retime"] = {"enabled": True, "lateral_accel_mps2": retime}
    return cfg


def _no_seed(facets):
    return {k: v for k, v in facets.items() if k != "seed"}


def test_runs_at_the_defaults_add_nothing_and_a_missing_key_is_its_default():
    assert _no_seed(run_facets({})) == _no_seed(run_facets(_cfg())) == default_facets()
    assert variant_labels([run_facets(_cfg()), run_facets({"mpc": {"mode": "barrier"}})]) == ["", ""]


def test_the_flow_variants_and_the_clearance_on_and_off_are_told_apart():
    flows = [run_facets(_cfg(flow=f)) for f in ("coupled_plan", "fixed", "coupled_ideal")]
    assert variant_labels(flows) == ["flow coupled_plan", "flow fixed", "flow coupled_ideal"]
    onoff = [run_facets(_cfg()), run_facets(_cfg(clearance=False))]
    assert variant_labels(onoff) == ["clearance on", "clearance off"]


def test_a_non_default_option_is_named_even_alone_and_an_unknown_run_gets_nothing():
    labels = variant_labels([run_facets(_cfg(flow="fixed", retime=0.05)), None])
    assert labels == ["flow fixed, retimed 0.05 m/s^2", ""]
    assert variant_labels([run_facets(_cfg(extruder=False))]) == ["no extruder"]
    assert variant_labels([run_facets(_cfg(retime=0.01)), run_facets(_cfg(retime=0.05))]) == [
        "retimed 0.01 m/s^2", "retimed 0.05 m/s^2"]


def test_the_seed_is_named_only_where_the_runs_differ_in_it():
    same = [run_facets({**_cfg(), "seed": 3}), run_facets({"mpc": {"mode": "quadratic"}, "seed": 3})]
    assert variant_labels(same) == ["", ""]
    seeds = [run_facets({**_cfg(), "seed": s}) for s in (0, 1, 2)]
    assert variant_labels(seeds) == ["seed 0", "seed 1", "seed 2"]


def test_the_paper_presets_abs_region_form_is_named():
    paper = {**_cfg(), "mpc": {"mode": "hybrid", "region_form": "abs"}}
    assert variant_labels([run_facets(_cfg()), run_facets(paper)]) == ["Eq. 8 two-sided", "Eq. 8 abs"]
    assert variant_labels([run_facets(paper)]) == ["Eq. 8 abs"]
