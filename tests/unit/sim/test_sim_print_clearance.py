"""Clearance of the nozzle and links to the printed structure (armstone.sim.print_clearance)."""

from __future__ import annotations

import numpy as np
import pytest

from armstone.sim.bead import DepositedBead
from armstone.sim.print_clearance import bead_cells, link_balls, signed_clearance
from armstone.task.layer import ORDER_STRIDE
from armstone.task.volume import PrintedVolume

W, H = 0.006, 0.006


def _line(layer, x, y0, y1, n=200):
    y = np.linspace(y0, y1, n)
    xyz = np.column_stack([np.full(n, x), y, np.full(n, (layer + 1) * H + 0.01)])
    s = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(xyz, axis=0), axis=1))])
    return DepositedBead(layer, s / 0.03, xyz, s, np.ones(n, bool))


def _cells(*beads):
    return bead_cells(PrintedVolume.from_beads([b.volume_input() for b in beads], W, H))


def test_signed_distance_to_a_bead_matches_its_box_geometry():
    cells = _cells(_line(0, 0.0, -0.5, 0.5))  # bead from z = 0 to 6 mm, |x| <= 3 mm
    rng = np.random.default_rng(0)
    later = np.full(1, 2 * ORDER_STRIDE)
    # above the middle: the vertical gap; beside it: the horizontal gap; inside: minus the depth
    z = rng.uniform(0.007, 0.04, 20)
    d = signed_clearance(cells, np.column_stack([np.zeros(20), np.zeros(20), z]), 0.0, later)
    np.testing.assert_allclose(d, z - H, atol=1e-9)
    x = rng.uniform(0.004, 0.04, 20)
    d = signed_clearance(cells, np.column_stack([x, np.zeros(20), np.full(20, 0.003)]), 0.0, later)
    np.testing.assert_allclose(d, x - W / 2, atol=1e-9)
    depth = rng.uniform(0.0002, 0.0029, 20)
    d = signed_clearance(cells, np.column_stack([np.zeros(20), np.zeros(20), H - depth]), 0.0, later)
    np.testing.assert_allclose(d, -depth, atol=1e-9)
    # a ball: its radius off; far away: the cap
    d = signed_clearance(cells, np.array([[0.0, 0.0, 0.02], [1.0, 1.0, 0.0]]), np.array([0.004, 0.0]),
                         np.full(2, 2 * ORDER_STRIDE), cap_m=0.05)
    np.testing.assert_allclose(d, [0.02 - H - 0.004, 0.05], atol=1e-9)


def test_only_material_printed_before_counts():
    cells = _cells(_line(1, 0.0, -0.5, 0.5))  # layer 1: z 6 .. 12 mm, laid over s = 0 .. 1 m
    p = np.array([[0.0, 0.4, 0.009]])  # inside the bead at s ~ 0.9 m
    assert signed_clearance(cells, p, 0.0, np.array([ORDER_STRIDE + 0.5]))[0] > 0.01
    assert signed_clearance(cells, p, 0.0, np.array([ORDER_STRIDE + 0.95]))[0] == pytest.approx(-0.003, abs=1e-6)


def test_cells_follow_only_extruded_stretches():
    b = _line(0, 0.0, -0.5, 0.5)
    b.extruding[100:] = False  # the second half is a travel move
    cells = _cells(b)
    assert cells.xy_end[:, 1].max() == pytest.approx(b.xyz_m[100, 1], abs=1e-12)  # extruding[99]: 99 -> 100
    assert np.max(np.linalg.norm(cells.xy_end - cells.xy, axis=1)) <= 0.001 + 1e-12
    np.testing.assert_allclose(cells.xy[1:], cells.xy_end[:-1], atol=1e-12)  # one unbroken stretch


def test_link_balls_stay_inside_their_capsules():
    class Caps:
        link = ["a", "b", "n"]
        frame = np.array([0, 1, 6])
        a = np.array([[0.0, 0, 0], [0, 0, 0], [0, 0, 0]])
        b = np.array([[0.1, 0, 0], [0, 0, 0], [0, 0, 0.1]])
        radius = np.array([0.04, 0.02, 0.03])

    cap, frac, rad = link_balls(Caps, exclude_frames=(6,))
    assert set(cap.tolist()) == {0, 1}
    assert np.all(np.diff(frac[cap == 0]) <= 0.5 * 0.04 / 0.1 + 1e-12)
    assert frac[cap == 0][0] == 0.0 and frac[cap == 0][-1] == 1.0


def test_height_map_holds_each_layer_top_over_its_bead_and_the_floor_elsewhere():
    from armstone.sim.print_heights import print_height_map
    from armstone.task.layer import NOZZLE_DOWN_WXYZ, Layer
    from armstone.task.print_task import PrintTask

    layers = []
    for L, y1 in enumerate((0.3, 0.1)):  # layer 1 is shorter than layer 0
        y = np.arange(0.0, y1 + 1e-9, 0.0025)
        xyz = np.column_stack([np.zeros(len(y)), y, np.full(len(y), (L + 1) * H + 0.01)])
        layers.append(Layer(L, xyz, np.tile(NOZZLE_DOWN_WXYZ, (len(y), 1)), y, y / 0.03, np.ones(len(y), bool),
                            (L + 1) * H, H))
    task = PrintTask("two", layers, W, H, 0.03, 0.0025, 0.01)
    h0 = print_height_map(task, 0, 0.005)
    h1 = print_height_map(task, 1, 0.005)
    x, y = np.array([0.0, 0.0, 0.0, 0.05]), np.array([0.05, 0.2, 0.5, 0.05])
    np.testing.assert_allclose(h0.sample(x, y)[0], [H, H, 0.0, 0.0], atol=1e-12)
    np.testing.assert_allclose(h1.sample(x, y)[0], [2 * H, H, 0.0, 0.0], atol=1e-12)  # only layers <= 1
    # cell centres within half the bead plus one cell (8 mm) of the path hold its top, the next ones the floor
    cx = h1.origin_xy[0] + 0.005 * np.arange(h1.heights.shape[0])
    cy = np.full(len(cx), h1.origin_xy[1] + 0.005 * 20)  # a row over the middle of layer 1
    got = h1.sample(cx, cy)[0]
    np.testing.assert_allclose(got[np.abs(cx) < 0.008 - 1e-9], 2 * H, rtol=0, atol=1e-15)
    np.testing.assert_array_equal(got[np.abs(cx) > 0.008 + 1e-9], 0.0)


def test_the_arm_starts_at_the_clearance_over_the_print():
    from dataclasses import replace as dc_replace

    from armstone.control.print_clearance import PrintHeightMap
    from armstone.control.settings import MPCSettings
    from armstone.sim.layer_run import start_lift_m
    from armstone.sim.session import LayerReference

    xyz = np.array([[0.5, 0.0, 0.014], [0.6, 0.0, 0.014]])  # 2 mm over a 12 mm top
    ref = LayerReference(1, np.array([0.0, 1.0]), np.array([0.0, 0.1]), xyz, np.tile([0.0, 1, 0, 0], (2, 1)),
                         np.ones(2, bool), np.array([0.0, 1.0]), np.zeros((2, 3)))
    hm = PrintHeightMap(np.array([0.0, -0.5]), 0.01, np.full((100, 100), 0.012))
    s = MPCSettings()
    assert start_lift_m(s, ref) == 0.0  # no map: as before
    assert start_lift_m(s, dc_replace(ref, print_heights=hm)) == pytest.approx(0.012 + s.print_clearance_m - 0.014)
    assert start_lift_m(dc_replace(s, print_clearance=False), dc_replace(ref, print_heights=hm)) == 0.0
    high = dc_replace(ref, xyz_m=xyz + [0, 0, 0.01], print_heights=hm)  # the paper's 1 cm lift: already clear
    assert start_lift_m(s, high) == 0.0


def test_the_clearance_is_the_same_taken_in_chunks(monkeypatch):
    import armstone.sim.print_clearance as pc

    rng = np.random.default_rng(3)
    xy = rng.uniform(0, 0.2, (3000, 2))
    cells = pc.BeadCells(xy, xy + rng.normal(0, 0.0007, (3000, 2)), np.zeros(3000), np.full(3000, 0.006),
                         rng.uniform(0, 10, 3000), 0.003)
    p = np.column_stack([rng.uniform(-0.02, 0.22, (500, 2)), rng.uniform(-0.002, 0.03, 500)])
    r, now = rng.uniform(0, 0.01, 500), rng.uniform(0, 10, 500)
    whole = pc.signed_clearance(cells, p, r, now)
    monkeypatch.setattr(pc, "_CHUNK", 7)
    np.testing.assert_array_equal(pc.signed_clearance(cells, p, r, now), whole)
    assert (whole < 0).any() and (whole > 0).any() and (whole == pc.CLEARANCE_CAP_M).any()


def _brute_force(cells, p, r, now, cap):
    """Every ball against every piece printed before it: the definition, with no search."""
    out = np.full(len(p), cap)
    for i in range(len(p)):
        k = cells.order < now[i]
        a, ab = cells.xy[k], cells.xy_end[k] - cells.xy[k]
        q = p[i, :2] - a
        f = np.clip(np.sum(q * ab, axis=1) / np.maximum(np.sum(ab * ab, axis=1), 1e-300), 0.0, 1.0)
        dxy = np.linalg.norm(q - f[:, None] * ab, axis=1) - cells.radius_m
        dz = np.maximum(cells.z_bottom[k] - p[i, 2], p[i, 2] - cells.z_top[k])
        inside = (dxy <= 0) & (dz <= 0)
        d = np.where(inside, np.maximum(dxy, dz), np.hypot(np.maximum(dxy, 0), np.maximum(dz, 0))) - r[i]
        out[i] = min(cap, d.min()) if len(d) else cap
    return out


def test_the_pruned_search_equals_every_piece_against_every_ball():
    import armstone.sim.print_clearance as pc

    rng = np.random.default_rng(11)
    n = 4000  # three layers of random 1 mm pieces over 20 cm, printed in layer order
    layer = rng.integers(0, 3, n)
    xy = rng.uniform(0, 0.2, (n, 2))
    cells = pc.BeadCells(xy, xy + rng.normal(0, 0.0005, (n, 2)), layer * H, (layer + 1) * H,
                         layer * ORDER_STRIDE + rng.uniform(0, 1, n), W / 2)
    m = 600  # points and balls over, beside, between and inside the layers, at moments in each layer
    p = np.column_stack([rng.uniform(-0.03, 0.23, (m, 2)), rng.uniform(-0.004, 0.06, m)])
    r = np.where(rng.uniform(size=m) < 0.5, 0.0, rng.uniform(0, 0.03, m))
    now = rng.integers(0, 3, m) * ORDER_STRIDE + rng.uniform(0, 1, m)
    for cap in (0.05, 0.01):
        got = pc.signed_clearance(cells, p, r, now, cap_m=cap)
        want = _brute_force(cells, p, r, now, cap)
        np.testing.assert_allclose(got, want, rtol=0, atol=1e-12)
        assert (want < -0.001).any() and (want > 0.005).any() and (want == cap).any()


def test_a_deeper_piece_than_the_nearest_ones_is_found():
    import armstone.sim.print_clearance as pc

    # a ball just inside ten short pieces round it, whose midpoints are the nearest in plan, and
    # deep inside a long piece through it whose midpoint is 14.5 mm off: its depth is the answer
    ang = np.linspace(0, 2 * np.pi, 10, endpoint=False)
    a = 0.0029 * np.column_stack([np.cos(ang), np.sin(ang)])
    xy = np.vstack([a, [[0.0, -0.001]]])
    xe = np.vstack([a + 1e-5, [[0.0, 0.03]]])
    n = len(xy)
    cells = pc.BeadCells(xy, xe, np.zeros(n), np.full(n, H), np.zeros(n), W / 2)
    p, r = np.array([[0.0, 0.0, H / 2]]), np.array([0.002])
    got = pc.signed_clearance(cells, p, r, np.ones(1))
    np.testing.assert_allclose(got, _brute_force(cells, p, r, np.ones(1), pc.CLEARANCE_CAP_M), atol=1e-12)
    assert got[0] == pytest.approx(-0.002 - W / 2, abs=1e-12)


def test_capsules_made_once_give_each_layer_the_clearance_made_without_them():
    """What a caller measuring several layers hands in (clearance_capsules) gives the figures
    layer_clearance makes with its own, exactly."""
    from pathlib import Path

    from armstone.robot.model import RobotModel
    from armstone.sim.print_clearance import clearance_capsules, layer_clearance
    from armstone.sim.trace import _ARRAYS, SimTrace

    model = RobotModel.load_dir(Path(__file__).resolve().parents[2] / "data" / "armstone_robot")
    rng = np.random.default_rng(1)
    n = 40
    arrays = {name: rng.normal(scale=0.05, size=(n,) + tuple(2 if t is None else t for t in tail))
              for name, tail in _ARRAYS.items()}
    bead = _line(0, 0.85, -0.1, 0.1, n)
    arrays.update(t_s=np.arange(n) * 0.01, s_m=bead.s_m, ee_true=np.column_stack([bead.xyz_m + [0, 0, 0.002],
                  np.zeros((n, 4))]), extruding=np.ones(n, bool), mpc_update=np.ones(n, bool),
                  iterations=np.ones(n, np.int64))
    trace = SimTrace(layer=1, barrier_names=["a", "b"], meta={"status": "complete"}, **arrays)
    volume = PrintedVolume.from_beads([bead.volume_input()], W, H)
    capsules = clearance_capsules(model)
    own = layer_clearance(trace, model, volume, 50.0)
    assert all(np.isfinite(v) for v in own.values())
    for _ in range(2):
        assert layer_clearance(trace, model, volume, 50.0, capsules=capsules) == own
