"""The drive between layers: straight when free, around the print otherwise, never across it."""

from __future__ import annotations

import numpy as np
import pytest

from armstone.errors import InputError
from armstone.plan.tcpp import seeds_for
from armstone.plan.transit import FootprintClear, plan_transit
from armstone.plan.transit_settings import TransitSettings
from armstone.plan.validity import MotionChecker
from armstone.task import Bead, PrintedVolume, order
from armstone.task.footprint import FootprintMap


def _map(xy):
    xy = np.asarray(xy, float)
    s = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(xy, axis=0), axis=1))])
    xyz = np.column_stack([xy, np.full(len(xy), 0.01)])
    bead = Bead(0, xyz, s, np.ones(len(s), bool), z_bottom_m=0.0, height_m=0.006)
    return FootprintMap.build(PrintedVolume([bead], 0.006), 0.8, 0.62, 0.01, 1.0)


def _line(a, b, n=400):
    return np.linspace(a, b, n)


SETTINGS = TransitSettings(time_limit_s=10.0)


def _plan(fm, start, goal, seed=0, settings=SETTINGS):
    ompl_seed, rng = seeds_for(seed, 10_000)
    validity = FootprintClear(fm, order(1, 0.0))
    lo, hi = fm.bounds_m
    return plan_transit(0, np.asarray(start, float), np.asarray(goal, float), validity, lo, hi, settings, ompl_seed,
                        rng), validity


def test_free_drive_is_straight():
    fm = _map(_line([0, 0], [2, 0]))
    tr, _ = _plan(fm, [0.0, -1.0, 0.0], [2.0, -1.2, 0.5])
    assert tr.stats["direct"] == 1.0 and len(tr.xyyaw) == 2
    assert (tr.from_layer, tr.to_layer) == (0, 1)


@pytest.mark.parametrize("seed", range(3))
def test_drive_goes_around_a_printed_wall(seed):
    fm = _map(_line([0, 0], [2, 0]))
    start, goal = [1.0, -0.9, 0.0], [1.0, 0.9, np.pi / 2]
    tr, validity = _plan(fm, start, goal, seed)
    assert tr.stats["direct"] == 0.0
    path = np.column_stack([tr.xyyaw, np.zeros(len(tr.xyyaw))])
    assert np.allclose(path[0, :3], start) and np.allclose(path[-1, :2], goal[:2])
    assert np.cos(path[-1, 2] - goal[2]) == pytest.approx(1.0)
    dense = MotionChecker(validity, 0.01, 0.01, require_progress=False).densify(path)
    assert np.all(validity.valid_many(dense))
    # it went round an end of the wall
    assert np.min(dense[:, 0]) < -0.3 or np.max(dense[:, 0]) > 2.3
    assert tr.stats["length_m"] > 1.8


def test_enclosed_start_is_an_input_error():
    square = np.concatenate([_line([-1.5, -1.5], [1.5, -1.5]), _line([1.5, -1.5], [1.5, 1.5]),
                             _line([1.5, 1.5], [-1.5, 1.5]), _line([-1.5, 1.5], [-1.5, -1.5])])
    fm = _map(square)
    with pytest.raises(InputError, match="no collision-free drive"):
        _plan(fm, [0.0, 0.0, 0.0], [0.0, 2.5, 0.0], settings=TransitSettings(time_limit_s=1.0))


def test_start_on_material_is_an_input_error():
    fm = _map(_line([0, 0], [2, 0]))
    with pytest.raises(InputError, match="stands on printed material"):
        _plan(fm, [1.0, 0.0, 0.0], [1.0, 1.0, 0.0])
