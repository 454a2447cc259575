"""Base-footprint contacts with printed beads, and the deposited bead's file."""

from __future__ import annotations

import numpy as np

from armstone.sim.bead import DepositedBead
from armstone.sim.contacts import footprint_contacts
from armstone.task.layer import ORDER_STRIDE
from armstone.task.volume import PrintedVolume


def _line_bead(layer, x, y0, y1, n=200):
    y = np.linspace(y0, y1, n)
    xyz = np.column_stack([np.full(n, x), y, np.full(n, 0.01)])
    s = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(xyz, axis=0), axis=1))])
    return DepositedBead(layer, s / 0.03, xyz, s, np.ones(n, bool))


def test_contacts_count_material_under_the_footprint_only():
    earlier = _line_bead(0, 1.0, -1.0, 1.0)
    vol = PrintedVolume.from_beads([earlier.volume_input()], 0.006, 0.006)
    poses = np.array([[1.0, 0.0, 0.0], [1.0 + 0.4 + 0.003 - 1e-4, 0.0, 0.0], [1.0 + 0.4 + 0.003 + 1e-3, 0.0, 0.0],
                      [1.0, 0.0, np.pi / 2], [3.0, 3.0, 0.3]])
    c = footprint_contacts(vol, poses, np.full(len(poses), 1.0 * ORDER_STRIDE), (0.8, 0.62))
    assert c[0] > 0 and c[1] > 0 and c[2] == 0 and c[3] > 0 and c[4] == 0
    # Rotated by 90 degrees the 0.8 m side lies along the line: more of it is covered.
    assert c[3] > c[0]


def test_current_layer_counts_only_what_was_printed_before():
    cur = _line_bead(1, 0.0, -1.0, 1.0)
    vol = PrintedVolume.from_beads([cur.volume_input()], 0.006, 0.006)
    pose = np.array([[0.0, 0.8, 0.0]])  # over the end of the line
    before = footprint_contacts(vol, pose, np.array([1 * ORDER_STRIDE + 0.1]), (0.8, 0.62))
    after = footprint_contacts(vol, pose, np.array([1 * ORDER_STRIDE + 2.0]), (0.8, 0.62))
    assert before[0] == 0 and after[0] > 0


def test_bead_round_trip(tmp_path):
    b = _line_bead(2, 0.5, 0.0, 0.3, n=37)
    b.extruding[10:15] = False
    back = DepositedBead.load(b.save(tmp_path / "bead.npz"))
    assert back.layer == 2
    for name in ("t_s", "xyz_m", "s_m", "extruding"):
        np.testing.assert_array_equal(getattr(back, name), getattr(b, name))
    assert len(back.extruded_xyz()) == 32


def test_prefiltered_counts_equal_brute_force_on_random_poses():
    """The footprint-map prefilter never drops a pose that touches material (seeded, 400 poses)."""
    rng = np.random.default_rng(3)
    t = np.linspace(0, 2 * np.pi, 400)
    xyz = np.stack([0.8 * np.cos(t), 0.5 * np.sin(2 * t), np.full_like(t, 0.016)], 1)
    s = np.concatenate([[0], np.cumsum(np.linalg.norm(np.diff(xyz, axis=0), axis=1))])
    vol = PrintedVolume.from_beads([(0, xyz, s, np.ones(len(t), bool)), (1, xyz[::-1], s, np.ones(len(t), bool))],
                                   0.006, 0.006)
    poses = np.column_stack([rng.uniform(-1.5, 1.5, 400), rng.uniform(-1.2, 1.2, 400), rng.uniform(-np.pi, np.pi, 400)])
    now = rng.uniform(0, 1000 + s[-1], 400)
    got = footprint_contacts(vol, poses, now, (0.8, 0.62))
    seg = vol.segments()
    pts = np.concatenate([seg.p0, 0.5 * (seg.p0 + seg.p1), seg.p1])
    order = np.concatenate([seg.order0, seg.order0, seg.order1])
    hx, hy = 0.4 + 0.003, 0.31 + 0.003
    for i, (x, y, yaw) in enumerate(poses):
        d = pts - (x, y)
        lx = np.cos(yaw) * d[:, 0] + np.sin(yaw) * d[:, 1]
        ly = -np.sin(yaw) * d[:, 0] + np.cos(yaw) * d[:, 1]
        want = int(np.count_nonzero((np.abs(lx) <= hx) & (np.abs(ly) <= hy) & (order < now[i])))
        assert got[i] == want
    assert (got > 0).sum() > 20 and (got == 0).sum() > 20


def test_the_bead_is_stored_as_byte_planes_and_read_back_bit_for_bit(tmp_path):
    import zipfile

    from armstone.io.artifact_files import save_npz_lzma

    rng = np.random.default_rng(3)
    n = 500
    xyz = np.cumsum(rng.normal(scale=1e-4, size=(n, 3)), axis=0) + [1.0, -2.0, 0.016]
    xyz[7] = [-0.0, np.nan, np.inf]  # every bit pattern comes back
    b = DepositedBead(2, np.arange(n) * 0.01 + 3.0, xyz, np.linspace(0, 0.4, n), rng.random(n) < 0.8)
    back = DepositedBead.load(b.save(tmp_path / "bead.npz"))
    for name in ("t_s", "xyz_m", "s_m", "extruding"):
        assert getattr(back, name).tobytes() == getattr(b, name).tobytes(), name
    assert back.layer == 2
    with zipfile.ZipFile(tmp_path / "bead.npz") as z:  # a plain .npz, deflated
        assert {i.compress_type for i in z.infolist()} == {zipfile.ZIP_DEFLATED}
    # simulate version 13's bead (plain LZMA columns) still reads
    with (tmp_path / "v1.npz").open("wb") as f:
        save_npz_lzma(f, {"format": np.asarray("armstone.sim.bead/1"), "layer": np.asarray(2), "t_s": b.t_s,
                          "xyz_m": b.xyz_m, "s_m": b.s_m, "extruding": b.extruding})
    old = DepositedBead.load(tmp_path / "v1.npz")
    assert old.xyz_m.tobytes() == b.xyz_m.tobytes() and old.extruding.tolist() == b.extruding.tolist()
