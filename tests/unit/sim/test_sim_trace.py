"""SimTrace: the file format round-trips, shapes are checked, region checks follow their frame."""

from __future__ import annotations

import zipfile

import numpy as np
import pytest

from armstone.io.artifact_files import save_npz_lzma
from armstone.sim.trace import (DELTA_SUFFIX, FLOAT32, GRID, GRIDDED, NEGATIVE_ZERO_SUFFIX, SimTrace, stored_values,
                                wrap_angle)


def random_trace(rng: np.random.Generator, n: int = 50, nb: int = 2) -> SimTrace:
    def q(k):
        v = rng.normal(size=(k, 4))
        return v / np.linalg.norm(v, axis=1, keepdims=True)

    upd = rng.random(n) < 0.3
    return SimTrace(
        layer=int(rng.integers(0, 5)), t_s=np.arange(n) * 0.01, s_m=np.arange(n) * 3e-4,
        base_true=rng.normal(size=(n, 3)), base_est=rng.normal(size=(n, 3)), base_ref=rng.normal(size=(n, 3)),
        region_r_minus=rng.random((n, 3)), region_r_plus=rng.random((n, 3)), base_vel_true=rng.normal(size=(n, 3)),
        q=rng.normal(size=(n, 6)),
        u_cmd=rng.normal(size=(n, 9)), ee_ref=np.column_stack([rng.normal(size=(n, 3)), q(n)]),
        ee_true=np.column_stack([rng.normal(size=(n, 3)), q(n)]), extruding=rng.random(n) < 0.8,
        barrier=rng.normal(size=(n, nb)), barrier_names=[f"b{i}" for i in range(nb)], mpc_update=upd,
        solve_time_s=np.where(upd, rng.random(n) * 1e-3, np.nan), iterations=np.where(upd, 1, 0),
        meta={"mode": "hybrid", "status": "complete", "seed": 3, "wall_time_s": 1.5},
    )


def test_save_load_round_trip(tmp_path):
    rng = np.random.default_rng(0)
    for i in range(3):
        tr = random_trace(rng, n=20 + 10 * i, nb=i)
        back = SimTrace.load(tr.save(tmp_path / f"t{i}.npz", tmp_path / f"w{i}.npz"), tmp_path / f"w{i}.npz")
        for name in SimTrace.field_names():
            a, b = getattr(tr, name), getattr(back, name)
            if isinstance(a, np.ndarray):
                # poses, commands and barriers are stored as float32 (poses and commands on the grid) and read
                # back as float64
                np.testing.assert_array_equal(stored_values(name, a), b)
                assert a.dtype == b.dtype
            else:
                assert a == b


def test_same_trace_same_bytes(tmp_path):
    tr = random_trace(np.random.default_rng(1))
    a = tr.save(tmp_path / "a.npz").read_bytes()
    b = SimTrace.load(tmp_path / "a.npz").save(tmp_path / "b.npz").read_bytes()
    assert a == b


def test_wall_clock_fields_go_to_the_timings_file_only(tmp_path):
    """Two runs of the same layer differ only in their solve times: their trace files are equal."""
    tr = random_trace(np.random.default_rng(5))
    other = random_trace(np.random.default_rng(5))
    other.solve_time_s = np.where(other.mpc_update, 2 * other.solve_time_s + 1e-3, np.nan)
    other.meta["wall_time_s"] = 99.0
    other.meta["cpu_time_s"] = 42.0
    a = tr.save(tmp_path / "a.npz", tmp_path / "ta.npz").read_bytes()
    b = other.save(tmp_path / "b.npz", tmp_path / "tb.npz").read_bytes()
    assert a == b
    assert (tmp_path / "ta.npz").read_bytes() != (tmp_path / "tb.npz").read_bytes()
    bare = SimTrace.load(tmp_path / "b.npz")
    assert np.isnan(bare.solve_time_s).all() and "wall_time_s" not in bare.meta and "cpu_time_s" not in bare.meta
    full = SimTrace.load(tmp_path / "b.npz", tmp_path / "tb.npz")
    np.testing.assert_array_equal(full.solve_time_s, other.solve_time_s)
    assert full.meta["wall_time_s"] == 99.0 and full.meta["cpu_time_s"] == 42.0


def test_a_version_2_trace_reads_its_own_solve_times(tmp_path):
    tr = random_trace(np.random.default_rng(6))
    old = {**tr.to_arrays(), **{k: v for k, v in tr.timing_arrays().items() if k != "format"}}
    old["format"] = np.asarray("armstone.sim.trace/2")
    old["meta"] = np.asarray(__import__("json").dumps(tr.meta, sort_keys=True))
    del old["wall_time_s"]
    np.savez(tmp_path / "v2.npz", **old)
    v2 = SimTrace.load(tmp_path / "v2.npz")
    np.testing.assert_array_equal(v2.solve_time_s, tr.solve_time_s)
    assert v2.meta["wall_time_s"] == 1.5


def test_float32_fields_keep_half_a_micrometre_and_a_version_3_trace_reads_in_full(tmp_path):
    tr = random_trace(np.random.default_rng(7), n=200)
    tr.ee_true[:, :3] += np.array([3.9, -3.9, 0.5])  # a few metres from the origin, as on a bowtie
    back = SimTrace.load(tr.save(tmp_path / "t.npz"))
    assert np.max(np.abs(back.ee_true[:, :3] - tr.ee_true[:, :3])) <= GRID / 2  # 4.8e-7 m
    np.testing.assert_array_equal(back.t_s, tr.t_s)  # time and arc length stay float64
    old = {**tr.to_arrays(), "format": np.asarray("armstone.sim.trace/3")}
    old.update({name: getattr(tr, name) for name in FLOAT32})  # /3 wrote float64
    np.savez(tmp_path / "v3.npz", **old)
    np.testing.assert_array_equal(SimTrace.load(tmp_path / "v3.npz").ee_true, tr.ee_true)


def test_the_planned_nozzle_speed_round_trips_and_a_version_4_trace_has_none(tmp_path):
    tr = random_trace(np.random.default_rng(8), n=100)
    assert tr.nozzle_speed_plan.shape == (100, 2) and np.isnan(tr.nozzle_speed_plan).all()  # not recorded
    tr.nozzle_speed_plan = np.random.default_rng(9).random((100, 2)) * 0.05
    back = SimTrace.load(tr.save(tmp_path / "t.npz"))
    np.testing.assert_allclose(back.nozzle_speed_plan, tr.nozzle_speed_plan, rtol=0, atol=GRID / 2)
    old = {k: v for k, v in tr.to_arrays().items() if k != "nozzle_speed_plan"}
    old["format"] = np.asarray("armstone.sim.trace/4")
    np.savez(tmp_path / "v4.npz", **old)
    v4 = SimTrace.load(tmp_path / "v4.npz")
    assert np.isnan(v4.nozzle_speed_plan).all()
    np.testing.assert_array_equal(v4.ee_true, back.ee_true)


def test_wrong_shape_is_named():
    tr = random_trace(np.random.default_rng(2))
    arrays = {n: getattr(tr, n) for n in SimTrace.field_names()}
    arrays["q"] = arrays["q"][:, :5]
    with pytest.raises(ValueError, match=r"SimTrace.q must have shape"):
        SimTrace(**arrays)


def test_other_format_is_refused(tmp_path):
    p = tmp_path / "x.npz"
    np.savez(p, format=np.asarray("something/1"))
    with pytest.raises(ValueError, match="expected format"):
        SimTrace.load(p)


def test_ee_error_is_translational_norm():
    tr = random_trace(np.random.default_rng(3))
    np.testing.assert_allclose(tr.ee_error_m(), np.linalg.norm(tr.ee_true[:, :3] - tr.ee_ref[:, :3], axis=1))


def test_outside_region_world_and_reference_frames():
    rng = np.random.default_rng(4)
    tr = random_trace(rng, n=200)
    # World frame: per-axis comparison of the raw differences.
    d = tr.base_true - tr.base_ref
    d[:, 2] = wrap_angle(d[:, 2])
    outside = np.any((d > tr.region_r_plus) | (-d > tr.region_r_minus), axis=1)
    np.testing.assert_array_equal(tr.outside_region("world"), outside)
    np.testing.assert_array_equal(tr.base_deviation("world"), d)
    # Reference frame: a pure offset along the reference's own x axis is inside r_x only there.
    tr.base_ref[:, 2] = rng.uniform(-np.pi, np.pi, len(tr))
    off = 0.05
    tr.base_true[:] = tr.base_ref
    tr.base_true[:, 0] += off * np.cos(tr.base_ref[:, 2])
    tr.base_true[:, 1] += off * np.sin(tr.base_ref[:, 2])
    tr.region_r_minus[:] = [1e-9, 1e-9, 1e-9]
    tr.region_r_plus[:] = [off + 1e-9, 1e-9, 1e-9]
    assert not tr.outside_region("reference").any()
    tr.region_r_minus[:], tr.region_r_plus[:] = tr.region_r_plus.copy(), tr.region_r_minus.copy()
    assert tr.outside_region("reference").all()  # the same offset with the bounds swapped is outside
    tilted = np.abs(np.sin(tr.base_ref[:, 2])) * off > 1e-6
    assert tr.outside_region("world")[tilted].all()


def test_yaw_wraps():
    a = np.array([np.pi + 0.1, -np.pi - 0.1, 0.3])
    np.testing.assert_allclose(wrap_angle(a), [-np.pi + 0.1, np.pi - 0.1, 0.3])


@pytest.mark.parametrize("seed", range(3))
def test_a_one_sided_region_is_judged_by_the_side_the_base_is_on(seed):
    rng = np.random.default_rng(seed)
    tr = random_trace(rng, n=300)
    tr.base_true[:] = tr.base_ref
    dy = rng.uniform(-0.05, 0.05, len(tr))
    tr.base_true[:, 1] += dy
    tr.region_r_minus[:] = [1.0, 0.0, 1.0]  # nothing below the reference in y, 3 cm above
    tr.region_r_plus[:] = [1.0, 0.03, 1.0]
    np.testing.assert_array_equal(tr.outside_region("world"), (dy < 0) | (dy > 0.03))


def test_new_region_fields_round_trip_and_a_version_1_trace_reads_its_symmetric_region(tmp_path):
    rng = np.random.default_rng(7)
    tr = random_trace(rng)
    back = SimTrace.load(tr.save(tmp_path / "t.npz"))
    np.testing.assert_array_equal(back.region_r_minus, stored_values("region_r_minus", tr.region_r_minus))
    np.testing.assert_array_equal(back.region_r_plus, stored_values("region_r_plus", tr.region_r_plus))
    assert not np.array_equal(back.region_r_minus, back.region_r_plus)
    old = {**tr.to_arrays(), "solve_time_s": tr.solve_time_s, "region_r_minus": tr.region_r_minus}
    old["format"] = np.asarray("armstone.sim.trace/1")
    old["region_r"] = old.pop("region_r_minus")
    del old["region_r_plus"]
    np.savez(tmp_path / "v1.npz", **old)
    v1 = SimTrace.load(tmp_path / "v1.npz")
    np.testing.assert_array_equal(v1.region_r_minus, tr.region_r_minus)
    np.testing.assert_array_equal(v1.region_r_plus, tr.region_r_minus)


def test_as_stored_is_what_the_file_gives_back(tmp_path):
    tr = random_trace(np.random.default_rng(4), n=50)
    back = SimTrace.load(tr.save(tmp_path / "trace.npz"))
    stored = tr.as_stored()
    for name in FLOAT32:
        assert getattr(stored, name).dtype == np.float64
        np.testing.assert_array_equal(getattr(stored, name), getattr(back, name))
    np.testing.assert_array_equal(stored.t_s, tr.t_s)  # float64 fields untouched
    assert tr.ee_true.dtype == np.float64 and not np.array_equal(tr.ee_true, stored.ee_true)  # the original kept


def test_the_file_is_a_plain_npz_with_poses_and_commands_as_grid_steps(tmp_path):
    """numpy.load reads trace.npz (deflated, tables column by column): the gridded fields are int32
    differences of their steps, the cumulative sum of which times grid_step is the stored float32 value;
    barrier, time, bools and ints are stored as they are; SimTrace.load hands everything on C-ordered."""
    tr = random_trace(np.random.default_rng(11), n=80, nb=2)
    tr.nozzle_speed_plan = np.random.default_rng(12).random((80, 2)) * 0.05  # recorded: on the grid as well
    path = tr.save(tmp_path / "t.npz")
    want = tr.to_arrays()
    with zipfile.ZipFile(path) as zf:
        assert {i.compress_type for i in zf.infolist()} == {zipfile.ZIP_DEFLATED}
    with np.load(path, allow_pickle=False) as data:
        assert float(data["grid_step"]) == GRID
        assert sorted(data.files) == sorted([n for n in want if n not in GRIDDED] + ["grid_step"]
                                             + [n + s for n in GRIDDED for s in (DELTA_SUFFIX, NEGATIVE_ZERO_SUFFIX)])
        for name in GRIDDED:
            d = data[name + DELTA_SUFFIX]
            assert d.dtype == np.int32 and d.shape == want[name].shape and (d.ndim == 1 or d.flags.f_contiguous)
            np.testing.assert_array_equal(np.cumsum(d, axis=0, dtype=np.int64) * data["grid_step"], want[name])
        for name in set(want) - set(GRIDDED):
            np.testing.assert_array_equal(data[name], want[name])
            assert data[name].dtype == want[name].dtype
        assert data["barrier"].dtype == np.float32 and data["iterations"].dtype == np.int64
    back = SimTrace.load(path)
    assert all(getattr(back, name).flags.c_contiguous for name in FLOAT32)
    for name in GRIDDED:
        v = getattr(back, name)
        np.testing.assert_array_equal(v / GRID, np.round(v / GRID))
    assert not np.array_equal(back.barrier / GRID, np.round(back.barrier / GRID))  # float32 alone
    np.testing.assert_array_equal(back.barrier, tr.barrier.astype(np.float32))


def _bits(a: np.ndarray) -> np.ndarray:
    return np.asarray(a, dtype=np.float32).view(np.uint32)


def test_format_7_gives_back_format_6s_float32_values_bit_for_bit(tmp_path):
    """Large first samples, negative values, -0.0 and fields off the grid (NaN, inf) included."""
    tr = random_trace(np.random.default_rng(12), n=300, nb=3)
    tr.ee_true[:, :3] += np.array([900.0, -900.0, 3.0])  # a first sample of ~1e9 steps, differences small
    tr.u_cmd[::7, 2] = -1e-8  # rounds to -0.0 on the grid
    tr.u_cmd[::11, 4] = 1e-8  # +0.0
    tr.base_vel_true[5:9] = -0.0
    tr.region_r_plus[3] = np.inf  # no region there: the field stays float32
    tr.nozzle_speed_plan[:] = np.nan  # not recorded: the same
    want = tr.to_arrays()
    assert (np.signbit(want["u_cmd"][::7, 2]) & (want["u_cmd"][::7, 2] == 0)).all()
    v6 = {**want, "format": np.asarray("armstone.sim.trace/6")}
    save_npz_lzma(tmp_path / "v6.npz", v6)
    back6 = SimTrace.load(tmp_path / "v6.npz")
    path = tr.save(tmp_path / "v7.npz")
    with np.load(path) as data:
        assert "ee_true" + DELTA_SUFFIX in data.files and "u_cmd" + DELTA_SUFFIX in data.files
        assert data["region_r_plus"].dtype == np.float32 and data["nozzle_speed_plan"].dtype == np.float32
        assert "region_r_plus" + DELTA_SUFFIX not in data.files and len(data["u_cmd" + NEGATIVE_ZERO_SUFFIX]) > 0
        assert data["ee_true" + DELTA_SUFFIX][0, 0] == round(float(want["ee_true"][0, 0]) / GRID)  # the first sample
    back = SimTrace.load(path)
    assert str(back.meta) == str(back6.meta)
    for name in FLOAT32:
        np.testing.assert_array_equal(_bits(getattr(back, name)), _bits(want[name]), err_msg=name)
        np.testing.assert_array_equal(_bits(getattr(back, name)), _bits(getattr(back6, name)), err_msg=name)
    for name in ("t_s", "s_m", "extruding", "mpc_update", "iterations"):
        np.testing.assert_array_equal(getattr(back, name), getattr(back6, name))
        assert getattr(back, name).dtype == getattr(back6, name).dtype


@pytest.mark.parametrize("seed", range(3))
def test_random_grid_values_round_trip_exactly(tmp_path, seed):
    rng = np.random.default_rng(seed)
    tr = random_trace(rng, n=int(rng.integers(1, 400)), nb=1)
    for name in GRIDDED:  # random walks of whole steps, of both signs, through zero, some at -0.0
        a = getattr(tr, name)
        first = rng.integers(-2**24, 2**24, size=a.shape[1:])  # up to 16 in value, float32's exact range
        steps = np.cumsum(rng.integers(-3000, 3000, size=a.shape), axis=0) + first
        v = steps * GRID
        v[rng.random(a.shape) < 0.05] = -0.0
        setattr(tr, name, v)
    back = SimTrace.load(tr.save(tmp_path / "t.npz"))
    for name in GRIDDED:
        np.testing.assert_array_equal(_bits(getattr(back, name)), _bits(stored_values(name, getattr(tr, name))))
