"""Capsule geometry: distances against brute force, proxies enclosing the hulls they stand for."""

from __future__ import annotations

import numpy as np

from armstone.robot.distance import segment_box_distance, segment_hits_expanded_box, segment_segment_distance
from armstone.robot.kinematics import ArmKinematics
from armstone.robot.proxies import CapsuleSet, fit_capsules, revolved_capsule


def _sample_segments(P: np.ndarray, k: int = 101) -> np.ndarray:
    t = np.linspace(0.0, 1.0, k)[None, :, None]
    return P[:, None, 0] + t * (P[:, 1] - P[:, 0])[:, None]


def test_segment_distance_matches_brute_force_including_points():
    rng = np.random.default_rng(0)
    n = 300
    P = rng.normal(size=(n, 4, 3))
    P[:100, 1] = P[:100, 0]  # first segment a point
    P[100:200, 3] = P[100:200, 2]  # second segment a point
    d = segment_segment_distance(P[:, 0], P[:, 1], P[:, 2], P[:, 3])
    s1, s2 = _sample_segments(P[:, :2]), _sample_segments(P[:, 2:])
    brute = np.array([np.min(np.linalg.norm(s1[i][:, None] - s2[i][None], axis=-1)) for i in range(n)])
    assert np.all(d <= brute + 1e-12)  # never above a distance actually realised
    assert np.all(brute - d < 0.05)  # and within the sampling step of it


def test_box_distance_and_slab_superset():
    rng = np.random.default_rng(1)
    n = 400
    P = rng.normal(scale=0.6, size=(n, 2, 3))
    half = np.array([0.4, 0.31, 0.15])
    d = segment_box_distance(P[:, 0], P[:, 1], half)
    pts = _sample_segments(P, 401)
    brute = np.linalg.norm(np.maximum(np.abs(pts) - half, 0.0), axis=-1).min(axis=1)
    assert np.all(d <= brute + 1e-9) and np.all(brute - d < 0.01)
    r = rng.uniform(0.0, 0.3, n)
    hit = segment_hits_expanded_box(P[:, 0], P[:, 1], half, r)
    assert np.all(hit[d < r])  # every true contact passes the cheap test


def test_fitted_capsules_enclose_their_points():
    rng = np.random.default_rng(2)
    for _ in range(20):
        pts = rng.normal(size=(60, 3)) * rng.uniform(0.01, 0.2, 3)
        for segments in (1, 2, 3):
            caps = fit_capsules(pts, segments)
            d = np.min([segment_segment_distance(a, b, pts, pts) - r for a, b, r in caps], axis=0)
            assert np.all(d <= 1e-9)
        a, b, r = revolved_capsule(pts)
        turned = pts @ np.array([[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]]).T
        assert np.all(segment_segment_distance(a, b, turned, turned) <= r + 1e-9)


def test_proxies_never_miss_a_hull_contact(model):
    """On random configurations: hull contact (pinocchio/coal) implies proxy contact."""
    import pinocchio as pin

    from armstone.robot.collision_pairs import _hull_geometry

    kin = ArmKinematics.from_model(model)
    caps = CapsuleSet.from_model(model, kin)
    pm, geom, links = _hull_geometry(model)
    geom.addAllCollisionPairs()
    pairs = {frozenset(p) for p in model.collision_pairs}
    keep = [k for k, cp in enumerate(geom.collisionPairs) if frozenset((links[cp.first], links[cp.second])) in pairs]
    gd, data = geom.createData(), pm.createData()
    q = np.random.default_rng(3).uniform(model.q_lower, model.q_upper, (300, kin.n))
    proxy = caps.contact(kin.fk_links(q))
    hull = np.zeros(len(q), dtype=bool)
    for i in range(len(q)):
        pin.computeCollisions(pm, data, geom, gd, q[i], False)
        hull[i] = any(gd.collisionResults[k].isCollision() for k in keep)
    assert hull.any() and (~hull).any()
    assert not np.any(hull & ~proxy)
    assert np.mean(proxy & ~hull) < 0.2  # conservative, but not absurdly
