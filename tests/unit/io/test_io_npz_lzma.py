"""save_npz_lzma and save_npz_deflate: a plain .npz numpy reads back, tables column by column, the same
bytes each time."""

from __future__ import annotations

import zipfile

import numpy as np

from armstone.io.artifact_files import open_npz, save_npz_deflate, save_npz_lzma


def _arrays(rng: np.random.Generator) -> dict[str, np.ndarray]:
    return {"format": np.asarray("armstone.x/1"), "layer": np.asarray(3, dtype=np.int64),
            "t_s": np.arange(500) * 0.01, "xyz": rng.normal(size=(500, 3)).astype(np.float32),
            "flag": rng.random(500) < 0.5, "empty": np.zeros((0, 2)), "cube": rng.normal(size=(4, 3, 2))}


def test_numpy_reads_it_back_equal_and_open_npz_hands_it_on_c_ordered(tmp_path):
    want = _arrays(np.random.default_rng(0))
    path = tmp_path / "a.npz"
    save_npz_lzma(path, want)
    with zipfile.ZipFile(path) as zf:
        assert {i.compress_type for i in zf.infolist()} == {zipfile.ZIP_LZMA}
    with np.load(path, allow_pickle=False) as data:
        assert sorted(data.files) == sorted(want)
        for k, v in want.items():
            np.testing.assert_array_equal(data[k], v)
            assert data[k].dtype == v.dtype and data[k].shape == v.shape
        assert data["xyz"].flags.f_contiguous and not data["xyz"].flags.c_contiguous  # stored column by column
    got = open_npz(path, "a test file")
    for k, v in want.items():
        np.testing.assert_array_equal(got[k], v)
        assert got[k].flags.c_contiguous and got[k].shape == v.shape  # 0-d stays 0-d
    assert got.text("format") == "armstone.x/1"


def test_the_same_arrays_give_the_same_bytes(tmp_path):
    save_npz_lzma(tmp_path / "a.npz", _arrays(np.random.default_rng(1)))
    save_npz_lzma(tmp_path / "b.npz", _arrays(np.random.default_rng(1)))
    assert (tmp_path / "a.npz").read_bytes() == (tmp_path / "b.npz").read_bytes()
    with zipfile.ZipFile(tmp_path / "a.npz") as zf:
        assert {i.date_time for i in zf.infolist()} == {(1980, 1, 1, 0, 0, 0)}  # no clock in the file


def test_the_deflated_writer_is_read_back_the_same_way(tmp_path):
    want = _arrays(np.random.default_rng(2))
    for level in (1, 9):
        save_npz_deflate(tmp_path / f"d{level}.npz", want, level=level)
        with zipfile.ZipFile(tmp_path / f"d{level}.npz") as zf:
            assert {i.compress_type for i in zf.infolist()} == {zipfile.ZIP_DEFLATED}
            assert {i.date_time for i in zf.infolist()} == {(1980, 1, 1, 0, 0, 0)}
        with np.load(tmp_path / f"d{level}.npz", allow_pickle=False) as data:
            assert data["xyz"].flags.f_contiguous
            for k, v in want.items():
                np.testing.assert_array_equal(data[k], v)
                assert data[k].dtype == v.dtype and data[k].shape == v.shape
    assert (tmp_path / "d9.npz").stat().st_size < (tmp_path / "d1.npz").stat().st_size  # the level is used
    save_npz_deflate(tmp_path / "again.npz", _arrays(np.random.default_rng(2)))
    assert (tmp_path / "again.npz").read_bytes() == (tmp_path / "d1.npz").read_bytes()
