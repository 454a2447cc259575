import re

import numpy as np
import pytest
from _reportviews import run_view, task_paths, task_view

from armstone.viz.report_build import ReportSettings, build_report
from armstone.viz.report_data import UpstreamView

SETTINGS = ReportSettings(title="armstone report: test", dpi=60, closeup_size_m=0.1, closeup_layer=None,
                          closeup_center_m=None, disagree_pct=25.0, bin_s=5.0)


@pytest.fixture(scope="module")
def views():
    paths = task_paths(2)
    runs = [run_view("quadratic", "external", paths, lag_s=0.3, noise_m=0.0005, seed=1, colour="#0072B2"),
            run_view("hybrid", "external", paths, lag_s=0.2, noise_m=0.0005, seed=2, colour="#009E73")]
    upstream = [UpstreamView("tcpp", "p" * 64, {"seed": 0}, {"layer0.nodes": 12.0},
                             {"layer0.plan_time_s": 1.5, "layer1.plan_time_s": 2.0})]
    return runs, task_view(paths), upstream


@pytest.fixture(scope="module")
def built(views, tmp_path_factory):
    runs, task, upstream = views
    out = tmp_path_factory.mktemp("report")
    return out, build_report(runs, task, upstream, out, SETTINGS, {"dpi": 60})


def test_the_page_shows_every_figure_it_names_and_nothing_is_fetched(built):
    out, res = built
    html = res.html.read_text()
    srcs = re.findall(r'<img src="([^"]+)"', html)
    assert len(srcs) == len(res.figures) == res.metrics["figures"]
    for s in srcs:
        assert (out / s).is_file() and (out / s).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert not re.search(r"(src|href)=\"(https?:)?//", html)
    assert not re.search(r"<script[^>]* src=", html)  # the 3D view's script is inline: nothing to fetch
    assert html.count("<script") == 2 and 'id="view3d"' in html
    # base paths per layer, close-ups and prints per run, Table I, Fig. 9, solve time, planning
    assert res.metrics["figures"] == 2 + 2 + 2 + 1 + 1 + 1 + 1


def test_table1_puts_the_paper_beside_the_run_and_says_by_how_much(built, views):
    _, res = built
    html = res.html.read_text()
    runs, _, _ = views
    m = runs[1].layers[0].metrics
    assert f"{m['ee_mean_mm']:.2f}" in html
    assert "6.75" in html  # the paper's L1 hybrid mean
    diff = 100 * (m["ee_mean_mm"] - 6.75) / 6.75
    assert f"{diff:+.0f} %" in html
    assert "Where the simulation disagrees" in html and "arm_sag" in html


def test_findings_are_stated_with_their_status(built):
    _, res = built
    html = res.html.read_text()
    assert "hybrid formulation" in html
    m = res.metrics
    assert m["claims_hold"] + m["claims_fail"] + m["claims_inconclusive"] + m["claims_not_tested"] == 5
    assert m["claims_not_tested"] >= 2  # no barrier run, no SLAM run
    assert "best time shift" in html


def test_every_artifact_key_is_printed_in_full(built, views):
    _, res = built
    html = res.html.read_text()
    runs, task, upstream = views
    for r in runs:
        for k in r.eval_keys + r.sim_keys:
            assert k in html
    assert task.key in html and upstream[0].key in html


def test_wall_clock_times_change_only_the_timings_files(views, built, tmp_path):
    """Two runs alike but for their solve and planning wall times: the same report.html and
    results figures; the times, their figures and their numbers, are on timings.html."""
    out, res = built
    runs, task, upstream = views
    paths = task_paths(2)
    slower = [run_view("quadratic", "external", paths, lag_s=0.3, noise_m=0.0005, seed=1, colour="#0072B2",
                       solve_scale=3.0),
              run_view("hybrid", "external", paths, lag_s=0.2, noise_m=0.0005, seed=2, colour="#009E73",
                       solve_scale=3.0)]
    up = [UpstreamView("tcpp", "p" * 64, {"seed": 0}, {"layer0.nodes": 12.0},
                       {"layer0.plan_time_s": 4.5, "layer1.plan_time_s": 1.0})]
    again = build_report(slower, task, up, tmp_path, SETTINGS, {"dpi": 60})
    assert again.html.read_bytes() == res.html.read_bytes()
    assert again.figures == res.figures
    for name in res.figures:
        same = (out / name).read_bytes() == (tmp_path / name).read_bytes()
        assert same != name.startswith("timings/"), name
    assert again.timings_html.read_bytes() != res.timings_html.read_bytes()
    page = res.timings_html.read_text()
    m = runs[0].layers[0].timings
    assert f"{m['solve_time_median_ms']:.2f}" in page and "plan_time_s" in page
    assert f"{m['solve_time_median_ms']:.2f}" not in res.html.read_text() and 'href="timings.html"' in res.html.read_text()
    assert "layer0.nodes" in res.html.read_text() and "plan_time_s" not in res.html.read_text()


def test_the_same_views_give_the_same_bytes(views, built, tmp_path):
    out, res = built
    runs, task, upstream = views
    again = build_report(runs, task, upstream, tmp_path, SETTINGS, {"dpi": 60})
    assert again.html.read_bytes() == res.html.read_bytes()
    for a, b in zip(res.figures, again.figures, strict=True):
        assert (out / a).read_bytes() == (tmp_path / b).read_bytes(), a


def test_a_report_without_simulation_arrays_still_renders(views, tmp_path):
    runs, task, _ = views
    bare = []
    for r in runs:
        layers = {L: type(lv)(index=lv.index, metrics=lv.metrics, eval_key=lv.eval_key) for L, lv in r.layers.items()}
        bare.append(type(r)(**{**r.__dict__, "layers": layers}))
    res = build_report(bare, None, [], tmp_path, SETTINGS, {})
    assert res.metrics["figures"] == 1  # Table I only
    assert "Table I" in res.html.read_text()
    assert np.isfinite(res.metrics["paper_disagreements"])
