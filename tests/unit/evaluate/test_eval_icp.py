"""ICP on real-looking print paths: a cross-hatch infill band following the paper's bowtie."""

import numpy as np
import pytest
from _evalpaths import infill_band

from armstone.evaluate.icp import align_path_icp, densify_polyline


@pytest.fixture(scope="module")
def bowtie():
    return infill_band()


def _rigid(yaw, offset, centre):
    c, s = np.cos(yaw), np.sin(yaw)
    R = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
    T = np.eye(4)
    T[:3, :3] = R
    T[:3, 3] = centre - R @ centre + offset
    return T


def _apply(T, p):
    return p @ T[:3, :3].T + T[:3, 3]


def test_densify_keeps_vertices_bounds_spacing_and_skips_breaks():
    p = np.array([[0.0, 0, 0], [0.01, 0, 0], [0.01, 0.0033, 0], [0.05, 0.0033, 0]])
    keep = np.array([True, True, False])
    d = densify_polyline(p, 0.001, keep)
    for v in p:
        assert np.min(np.linalg.norm(d - v, axis=1)) < 1e-12
    steps = np.linalg.norm(np.diff(d, axis=0), axis=1)
    assert steps[:-1].max() <= 0.001 + 1e-12  # filled segments
    assert steps[-1] == pytest.approx(0.04)  # the break is one jump
    assert len(d) == 10 + 4 + 1 + 1


@pytest.mark.parametrize("seed", range(3))
def test_icp_recovers_a_known_rigid_offset_of_a_print_path(bowtie, seed):
    rng = np.random.default_rng(seed)
    ref = bowtie["xyz"]
    offset = rng.uniform(-0.015, 0.015, 3)  # up to 1.5 lines of infill away
    yaw = rng.uniform(-0.01, 0.01)
    exec2ref = _rigid(yaw, offset, ref.mean(axis=0))
    noise = 0.0005
    exe = _apply(exec2ref, ref) + rng.normal(0.0, noise, ref.shape)
    res = align_path_icp(exe, ref)
    residual = res.ref2exec @ exec2ref  # identity when the alignment undoes the offset
    assert np.linalg.norm(residual[:3, 3]) < 2e-4
    assert np.arccos(np.clip((np.trace(residual[:3, :3]) - 1) / 2, -1, 1)) < 2e-4
    # what is left is the noise across the path: a 2-D normal's mean norm, sigma * sqrt(pi / 2)
    assert res.mean_m == pytest.approx(noise * np.sqrt(np.pi / 2), rel=0.1)
    assert res.fitness == pytest.approx(1.0)


def test_a_lag_along_the_path_is_matched_away_as_the_paper_reads_its_icp_error(bowtie):
    ref, t = bowtie["xyz"], bowtie["t"]
    lag_s = 0.3  # 9 mm behind at 3 cm/s, most of Table I's mean errors
    exe = np.column_stack([np.interp(t - lag_s, t, ref[:, k]) for k in range(3)])
    time_matched = np.linalg.norm(exe - ref, axis=1).mean()
    res = align_path_icp(exe, ref)
    assert time_matched > 0.008
    assert res.mean_m < 0.1 * time_matched


def test_from_the_identity_point_to_point_icp_slides_and_the_time_matched_start_does_not(bowtie):
    """The failure the time-matched start exists for (docs api-notes): same ICP, two starts."""
    ref = bowtie["xyz"]
    exec2ref = _rigid(0.004, np.array([0.006, -0.004, -0.003]), ref.mean(axis=0))
    exe = _apply(exec2ref, ref)
    kw = dict(max_iterations=30)
    timed = align_path_icp(exe, ref, init="time_matched", **kw)
    ident = align_path_icp(exe, ref, init="identity", **kw)
    err = lambda r: np.linalg.norm((r.ref2exec @ exec2ref)[:3, 3])  # noqa: E731
    assert err(timed) < 1e-4
    assert err(ident) > 10 * err(timed)


def test_identical_paths_align_with_the_identity_and_zero_error(bowtie):
    ref = bowtie["xyz"]
    res = align_path_icp(ref.copy(), ref)
    np.testing.assert_allclose(res.ref2exec, np.eye(4), atol=1e-9)
    assert res.mean_m < 1e-9
    assert res.rotation_rad < 1e-9


def test_bad_inputs_are_named():
    with pytest.raises(ValueError, match="p_exec"):
        align_path_icp(np.zeros((2, 3)), np.zeros((2, 3)))
    with pytest.raises(ValueError, match="paired"):
        align_path_icp(np.random.default_rng(0).normal(size=(10, 3)), np.zeros((12, 3)))


def test_icp_recovers_an_offset_of_the_papers_bowtie_layer():
    """The real task (armstone.task): layer 1 of the bowtie, 20,773 samples, 51.93 m."""
    from armstone.task import bowtie_task

    ref = bowtie_task(1).layers[0].xyz_m
    rng = np.random.default_rng(11)
    exec2ref = _rigid(np.deg2rad(0.3), np.array([0.008, 0.006, -0.004]), ref.mean(axis=0))
    exe = _apply(exec2ref, ref) + rng.normal(0.0, 0.001, ref.shape)
    res = align_path_icp(exe, ref)
    residual = res.ref2exec @ exec2ref
    assert np.linalg.norm(residual[:3, 3]) < 2e-4
    # the alignment carries the executed path's centroid back onto the design's
    np.testing.assert_allclose(res.shift_m, ref.mean(axis=0) - exe.mean(axis=0), atol=2e-4)
    assert res.mean_m == pytest.approx(0.001 * np.sqrt(np.pi / 2), rel=0.1)


def test_icp_runs_on_the_threads_it_is_given_and_restores_open3d_s_limit(bowtie, monkeypatch):
    from armstone.io.open3d_loader import import_open3d

    utility = import_open3d().utility
    seen = []
    reg = import_open3d().pipelines.registration
    real_icp = reg.registration_icp

    def spy(*a, **k):
        seen.append(utility.get_max_threads())
        return real_icp(*a, **k)

    monkeypatch.setattr(reg, "registration_icp", spy)
    rng = np.random.default_rng(4)
    ref = bowtie["xyz"]
    exe = ref + np.array([0.003, -0.002, 0.0]) + rng.normal(0.0, 0.0005, ref.shape)
    utility.set_max_threads(2)
    one = align_path_icp(exe, ref, threads=1)
    two = align_path_icp(exe, ref, threads=2)
    assert seen == [1, 2] and utility.get_max_threads() == 2
    np.testing.assert_allclose(one.ref2exec, two.ref2exec, atol=1e-12)
    with pytest.raises(ValueError, match="at least 1"):
        align_path_icp(exe, ref, threads=0)
