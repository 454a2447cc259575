"""The command CSV: header, fixed formatting, round trip."""

from __future__ import annotations

import numpy as np
import pytest

from armstone.io.commands_csv import command_columns, read_commands_csv, write_commands_csv


def test_round_trip_and_header(tmp_path):
    rng = np.random.default_rng(0)
    t = np.arange(500) * 0.01
    u = rng.normal(scale=0.1, size=(500, 9))
    p = write_commands_csv(tmp_path / "c.csv", t, u)
    header, data = read_commands_csv(p)
    assert header == command_columns(6) == ["t_s", "v_x_mps", "v_y_mps", "omega_radps"] + [f"qd{i}_radps" for i in range(1, 7)]
    np.testing.assert_allclose(data[:, 0], t, rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(data[:, 1:], u, rtol=0, atol=5e-7 + 1e-15)  # 1e-6 resolution, rounded
    text = p.read_text()
    comment = [ln for ln in text.splitlines() if ln.startswith("# ")]
    assert text.count("\n") == 501 + len(comment)
    assert any("base frame" in ln for ln in comment) and any("rad/s" in ln for ln in comment)
    np.testing.assert_allclose(np.loadtxt(p, delimiter=",", skiprows=len(comment) + 1), data)  # plain readers skip it too


def test_same_input_same_bytes(tmp_path):
    t = np.arange(10) * 0.01
    u = np.tile(np.linspace(-1, 1, 9), (10, 1)) / 3
    a = write_commands_csv(tmp_path / "a.csv", t, u).read_bytes()
    b = write_commands_csv(tmp_path / "b.csv", t, u.copy()).read_bytes()
    assert a == b


def test_shape_mismatch_is_named(tmp_path):
    with pytest.raises(ValueError, match=r"u_cmd must have shape \(3, 3 \+ n_joints\)"):
        write_commands_csv(tmp_path / "x.csv", np.zeros(3), np.zeros((4, 9)))
