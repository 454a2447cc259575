"""A layer and a run evaluated end to end on synthetic recordings of known error."""

import numpy as np
import pytest
from _evalpaths import executed_layer, infill_band

from armstone.evaluate import EvaluationParams, ExecutedLayer, ReferencePath, evaluate_layer, evaluate_run

PARAMS = EvaluationParams(
    icp_init="time_matched", icp_max_correspondence_m=0.01, icp_max_iterations=50, icp_relative_fitness=1e-7,
    icp_relative_rmse=1e-7, icp_target_spacing_m=5e-4, base_path_spacing_m=0.005, min_step_m=1e-6, base_min_speed_mps=1e-4,
    base_turn_quantile=0.9, region_frame="world", bead_width_m=0.006, spacing_min_ds_m=0.03,
    spacing_search_radius_m=0.02, spacing_nominal_tolerance=0.2, spacing_window=8,
    time_shift_max_s=0.5, time_shift_step_s=0.01,
)


@pytest.fixture(scope="module")
def band():
    return infill_band(outline=0.5 * np.array([[-1.0, -0.5], [-1.0, 0.5], [0.0, 0.15], [1.0, 0.5], [1.0, -0.5], [0.0, -0.15]]))


def _ref(p):
    return ReferencePath(p["xyz"], p["s"], np.ones(len(p["s"]), dtype=bool))


def test_a_rigid_offset_shows_in_the_mean_error_and_vanishes_after_icp(band):
    off = (0.003, -0.004, -0.002)
    arrays, T = executed_layer(band, offset_m=off)
    ev = evaluate_layer(_ref(band), ExecutedLayer(**arrays), PARAMS)
    m = ev.metrics
    assert m["ee_mean_mm"] == pytest.approx(1e3 * np.linalg.norm(off), rel=1e-6)
    assert m["ee_std_mm"] == pytest.approx(0.0, abs=1e-6)
    assert m["ee_vertical_mean_mm"] == pytest.approx(-2.0)
    assert m["icp_mm"] < 0.01
    assert m["icp_shift_z_mm"] == pytest.approx(2.0, abs=0.01)
    assert m["s_covered_share"] == pytest.approx(1.0, abs=1e-3)
    assert m["ref_mismatch_max_mm"] < 0.5
    assert m["line_spacing_err_mean_mm"] < 0.01  # a rigid shift keeps the infill intact
    np.testing.assert_allclose(ev.icp.ref2exec @ T, np.eye(4), atol=1e-5)


def test_a_lag_is_along_track_and_the_icp_error_stays_small(band):
    arrays, _ = executed_layer(band, lag_s=0.25)
    m = evaluate_layer(_ref(band), ExecutedLayer(**arrays), PARAMS).metrics
    assert m["ee_mean_mm"] > 5.0
    assert m["ee_along_mean_mm"] < -4.0  # behind
    assert m["icp_mm"] < 0.2 * m["ee_mean_mm"]


def test_a_run_that_stopped_halfway_covers_half_the_layer(band):
    arrays, _ = executed_layer(band)
    half = len(arrays["t_s"]) // 2
    cut = {k: v[:half] for k, v in arrays.items()}
    m = evaluate_layer(_ref(band), ExecutedLayer(**cut), PARAMS).metrics
    assert m["s_covered_share"] == pytest.approx(0.5, abs=0.01)
    assert m["icp_mm"] < 0.01


def test_a_run_registers_layers_and_names_metrics_per_layer(band):
    rng = np.random.default_rng(3)
    upper = infill_band(outline=0.5 * np.array([[-1.0, -0.5], [-1.0, 0.5], [0.0, 0.15], [1.0, 0.5], [1.0, -0.5],
                                                [0.0, -0.15]]), tilt_rad=0.4, z_m=0.022)
    a0, _ = executed_layer(band, offset_m=(0.002, 0.0, 0.0), rng=rng)
    a1, _ = executed_layer(upper, offset_m=(0.002, 0.003, 0.0), rng=rng)
    run = evaluate_run(iter([(0, _ref(band), ExecutedLayer(**a0)), (1, _ref(upper), ExecutedLayer(**a1))]), PARAMS,
                       registration_radius_m=0.01)
    flat = run.flat_metrics()
    assert flat["layer1.misalign_mean_mm"] == pytest.approx(3.0, abs=1e-3)
    assert "layer0.misalign_mean_mm" not in flat
    assert flat["layers"] == 2.0
    assert flat["ee_mean_mm"] == pytest.approx(
        (flat["layer0.ee_mean_mm"] * flat["layer0.samples"] + flat["layer1.ee_mean_mm"] * flat["layer1.samples"])
        / (flat["layer0.samples"] + flat["layer1.samples"]))
    assert flat["ee_max_mm"] == max(flat["layer0.ee_max_mm"], flat["layer1.ee_max_mm"])
    with pytest.raises(ValueError, match="twice"):
        evaluate_run(iter([(0, _ref(band), ExecutedLayer(**a0))] * 2), PARAMS, registration_radius_m=0.01)
