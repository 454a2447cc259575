"""A layer's reference on the retimed clock (armstone.sim.retimed): the base reference and the regions
stay where they were along the path, only later."""

from __future__ import annotations

import numpy as np
import pytest

from armstone.plan.retime_settings import RetimeSettings
from armstone.sim.retimed import retime_meta, retimed_reference
from armstone.sim.session import LayerReference

SPEED = 0.03


def _ref(rng) -> LayerReference:
    """An L of 2.5 mm samples at 3 cm/s; a base reference at 30 Hz and regions at 10 Hz on its clock."""
    corner = 0.3
    s = np.arange(0.0, 0.6, 0.0025)
    xyz = np.column_stack([np.minimum(s, corner), np.maximum(s - corner, 0.0), np.full(len(s), 0.02)])
    t = s / SPEED
    quat = np.tile([0.0, 1.0, 0.0, 0.0], (len(s), 1))
    bt = np.arange(0.0, t[-1], 1 / 30.0)
    base = np.column_stack([np.interp(bt, t, xyz[:, 0]) - 0.4, np.interp(bt, t, xyz[:, 1]), rng.normal(size=len(bt))])
    rt = np.arange(0.0, t[-1], 0.1)
    lo, hi = rng.uniform(0.01, 0.1, (len(rt), 3)), rng.uniform(0.01, 0.1, (len(rt), 3))
    return LayerReference(0, t, s, xyz, quat, np.ones(len(s), bool), bt, base, rt, lo, hi)


@pytest.mark.parametrize("seed", range(3))
def test_the_base_and_the_regions_keep_their_place_along_the_path(seed):
    rng = np.random.default_rng(seed)
    ref = _ref(rng)
    new, r = retimed_reference(ref, RetimeSettings(enabled=True))
    assert new.t_s[-1] > ref.t_s[-1] + 0.1  # the corner is taken slower
    np.testing.assert_array_equal(new.s_m, ref.s_m)
    np.testing.assert_array_equal(new.base_xyyaw, ref.base_xyyaw)
    np.testing.assert_array_equal(new.region_r_minus, ref.region_r_minus)
    # each base sample stands beside the same s of the path on either clock
    s_old = np.interp(ref.base_t_s, ref.t_s, ref.s_m)
    s_new = np.interp(new.base_t_s, new.t_s, new.s_m)
    np.testing.assert_allclose(s_new, s_old, atol=1e-12)
    np.testing.assert_allclose(np.interp(new.region_t_s, new.t_s, new.s_m),
                               np.interp(ref.region_t_s, ref.t_s, ref.s_m), atol=1e-12)
    assert np.all(np.diff(new.base_t_s) > 0) and np.all(np.diff(new.region_t_s) > 0)
    assert r.added_s == pytest.approx(new.t_s[-1] - ref.t_s[-1])
    assert retime_meta(RetimeSettings())["lateral_accel_mps2"] == RetimeSettings().lateral_accel_mps2


def test_a_reference_without_regions_stays_without():
    from dataclasses import replace

    ref = replace(_ref(np.random.default_rng(0)), region_t_s=None, region_r_minus=None, region_r_plus=None)
    new, _ = retimed_reference(ref, RetimeSettings(enabled=True))
    assert new.region_t_s is None and new.t_s[-1] > ref.t_s[-1]
