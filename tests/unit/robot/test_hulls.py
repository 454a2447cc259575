"""The exact check behind the proxies: placo's answer wherever the proxies flag a contact."""

from __future__ import annotations

import numpy as np
import pytest

from armstone.robot.batch_ik import solve_axis_ik
from armstone.robot.distance import segment_segment_distance
from armstone.robot.hulls import HullSet, _coal_parts, exact_contact, unique_rows
from armstone.robot.kinematics import ArmKinematics
from armstone.robot.proxies import CapsuleSet


@pytest.fixture(scope="module", params=[1, 2], ids=["1 segment", "2 segments"])
def sets(model, request):
    kin = ArmKinematics.from_model(model)
    caps = CapsuleSet.from_model(model, kin, segments=request.param)
    return kin, caps, HullSet.from_model(model, kin, caps)


def _configurations(model, kin, rng):
    """Uniform configurations, plus nozzle-down IK solutions near the floor all around the arm,
    beside the base, where the proxies' false contacts with the base box are common."""
    q = rng.uniform(model.q_lower, model.q_upper, (600, kin.n))
    n = 1500
    r, a = rng.uniform(0.1, 0.7, n), rng.uniform(-np.pi, np.pi, n)
    p = np.column_stack([r * np.cos(a), r * np.sin(a), rng.uniform(-0.04, 0.0, n)])
    q0 = rng.uniform(model.q_lower, model.q_upper, (n, kin.n))
    qs, ok = solve_axis_ik(kin, p, np.tile([0.0, 0.0, -1.0], (n, 1)), q0, model.q_lower, model.q_upper)
    return np.concatenate([q, qs[ok]])


def test_exact_check_agrees_with_placo_where_the_proxies_flag_contact(model, sets):
    from armstone.robot.ik import NozzleIK

    kin, caps, hulls = sets
    placo = NozzleIK(model, library_size=0)
    q = _configurations(model, kin, np.random.default_rng(7))
    links = kin.fk_links(q)
    flagged = caps.contact(links)
    exact = exact_contact(caps, hulls, links)
    ref = np.array([bool(placo.collisions(qi)) for qi in q])
    print(f"{len(q)} configurations, {flagged.sum()} flagged, {ref.sum()} in contact for placo")
    assert not np.any(exact & ~flagged)  # settles the proxies' flags, adds none
    assert np.array_equal(exact[flagged], ref[flagged])
    assert np.sum(flagged & ~ref) >= 20  # there were false contacts to clear
    assert not np.any(ref & ~flagged)  # and the proxies miss none (so exact == placo everywhere)


def test_turning_placements_is_turning_joint_one(model, sets):
    kin, _, hulls = sets
    rng = np.random.default_rng(1)
    q = rng.uniform(model.q_lower, model.q_upper, (50, kin.n))
    phi = rng.uniform(-np.pi, np.pi, 50)
    parts = rng.integers(0, len(hulls.names), 50)
    turned = hulls.placements(parts, kin.fk_links(q), turn=phi)
    q2 = q.copy()
    q2[:, 0] += phi
    assert np.allclose(turned, hulls.placements(parts, kin.fk_links(q2)), atol=1e-12)
    fixed = hulls.frame[parts] < 0
    assert np.allclose(turned[fixed], hulls.frame2part[parts[fixed]])


def test_each_part_lies_inside_the_capsules_that_stand_for_it(model, sets):
    _, caps, hulls = sets
    _, geoms, _, _ = _coal_parts(hulls.urdf_path)
    for part in np.unique(hulls.capsule_part[hulls.capsule_part >= 0]):
        g = geoms[part]
        if hasattr(g, "points"):
            pts = np.array(g.points())
        else:  # the nozzle cylinder: rings at both ends
            a = np.linspace(0, 2 * np.pi, 24, endpoint=False)
            ring = np.stack([g.radius * np.cos(a), g.radius * np.sin(a), np.zeros_like(a)], axis=1)
            pts = np.concatenate([ring + [0, 0, -g.halfLength], ring + [0, 0, g.halfLength]])
        T = hulls.frame2part[part]
        local = pts @ T[:3, :3].T + T[:3, 3]  # in the link frame, where the capsules are
        k = np.flatnonzero(hulls.capsule_part == part)
        d = np.min([segment_segment_distance(caps.a[i], caps.b[i], local, local) - caps.radius[i] for i in k], axis=0)
        assert np.all(d <= 1e-6), hulls.names[part]


def test_unique_rows_sorts_and_drops_repeats():
    got = unique_rows(np.array([3, 1, 3, 1]), np.array([2, 5, 2, 4]))
    assert got.tolist() == [[1, 4], [1, 5], [3, 2]]
    assert unique_rows(np.zeros(0, int), np.zeros(0, int)).shape == (0, 2)


def test_box_contact_any_asks_what_box_contact_asks_and_answers_the_same(model, sets):
    """The rounds of box_contact_any make box_contact's queries (each group's parts in order until
    one touches) and give its answers, placing only the parts they query."""
    kin, caps, hulls = sets
    rng = np.random.default_rng(3)
    q = _configurations(model, kin, rng)[:400]
    links = kin.fk_links(q)
    moving = np.flatnonzero(hulls.frame >= 0)
    items = np.repeat(np.arange(len(q)), 4)
    parts = rng.choice(moving, len(items))
    turn = rng.uniform(-np.pi, np.pi, len(q))[items]
    order = rng.permutation(len(items))  # groups need not be contiguous
    items, parts, turn = items[order], parts[order], turn[order]
    ref, n_ref = hulls.box_contact(parts, hulls.placements(parts, links[items], turn), group=items)
    got, n_got = hulls.box_contact_any(parts, links[items], turn, items)
    assert np.array_equal(got, ref)
    assert n_got == n_ref
    assert 0 < ref.sum() < len(np.unique(items))  # some configurations touch the box, some do not
