"""The map builder: RI against brute force, determinism, and its refusals."""

from __future__ import annotations

import copy
import numpy as np
import pytest
import yaml

from armstone.errors import InputError
from armstone.robot.batch_ik import solve_axis_ik
from armstone.robot.branch_names import BRANCH_NAMES, branch_id
from armstone.robot.branches import branch_classes
from armstone.reach.build import build_reachability_map, diverse_seeds
from armstone.reach.map_settings import MapSettings
from armstone.reach.layers import shared_seeds
from armstone.reach.orientations import orientation_matrices
from armstone.robot.hulls import HullSet, exact_contact
from armstone.robot.kinematics import ArmKinematics
from armstone.robot.proxies import CapsuleSet

from reach_test_paths import ROOT, SMALL


def brute_force_ri(model, rm, which, voxel, rng, seeds=48, branch=None):
    """RI of one voxel from scratch: every (direction, yaw) turned to the voxel's azimuth, full 6-D
    IK from many random seeds, contact checked exactly (as placo) where the arm really is; only
    solutions of IK branch class ``branch`` (an id) count when it is given."""
    kin = ArmKinematics.from_model(model)
    caps = CapsuleSet.from_model(model, kin)
    hulls = HullSet.from_model(model, kin, caps)
    centre = rm.origin_m + (np.asarray(voxel) + 0.5) * rm.resolution_m
    rho, phi = np.hypot(centre[0], centre[1]), np.arctan2(centre[1], centre[0])
    r_k = np.rint(rho / rm.resolution_m) * rm.resolution_m
    c, s = np.cos(phi), np.sin(phi)
    Rz = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
    p = np.array([r_k * c, r_k * s, centre[2]])
    R = Rz @ orientation_matrices(rm.directions[which], rm.n_yaw)  # (d, yaw, 3, 3)
    R = R.reshape(-1, 3, 3)
    reached = 0
    for Rt in R:
        q0 = rng.uniform(model.q_lower, model.q_upper, (seeds, kin.n))
        q, ok = solve_axis_ik(kin, np.tile(p, (seeds, 1)), np.tile(Rt[:, 2], (seeds, 1)), q0,
                              model.q_lower, model.q_upper, max_iters=60)
        if not ok.any():
            continue
        q = q[ok]
        if branch is not None:
            q = q[branch_classes(kin, q) == branch]
            if not len(q):
                continue
        free = ~exact_contact(caps, hulls, kin.fk_links(q))
        for qi in q[free]:  # then turn the last joint to the sample's yaw
            x = kin.fk(qi)[:3, 0]
            dpsi = np.arctan2(np.cross(x, Rt[:, 0]) @ Rt[:, 2], x @ Rt[:, 0])
            q6 = qi[-1] + dpsi
            if any(model.q_lower[-1] <= q6 + k * 2 * np.pi <= model.q_upper[-1] for k in (-1, 0, 1)):
                reached += 1
                break
    return reached / len(R)


def test_ri_matches_brute_force_on_random_voxels(model, small_map):
    rng = np.random.default_rng(0)
    grid = small_map.ri["print"]
    pos = np.argwhere(grid > 0)
    zero = np.argwhere((grid == 0))
    pick = np.concatenate([pos[rng.choice(len(pos), 8, replace=False)], zero[rng.choice(len(zero), 4, replace=False)]])
    diffs = []
    for v in pick:
        brute = brute_force_ri(model, small_map, "print", v, rng)
        diffs.append(grid[tuple(v)] - brute)
    diffs = np.array(diffs)
    print("map - brute force:", np.round(diffs, 3))
    # the map keeps a few solutions per target; brute force tries many seeds: close, and rarely above
    assert np.mean(np.abs(diffs)) < 0.1
    assert np.mean(diffs > 0.2) <= 0.1


def test_per_branch_ri_matches_brute_force_in_that_branch(model, small_map):
    rng = np.random.default_rng(1)
    home = BRANCH_NAMES[int(branch_classes(ArmKinematics.from_model(model), model.q_home))]
    grid = small_map.ri[f"print@{home}"]
    pos = np.argwhere(grid > 0)
    # voxels another class reaches but this one does not: where a branch-blind map misleads
    other = np.argwhere((grid == 0) & (small_map.ri["print"] > 0))
    assert len(other), "every voxel any class reaches is reached by the home class too"
    pick = np.concatenate([pos[rng.choice(len(pos), 6, replace=False)], other[rng.choice(len(other), 4, replace=False)]])
    diffs = np.array([grid[tuple(v)] - brute_force_ri(model, small_map, "print", v, rng, branch=branch_id(home))
                      for v in pick])
    print("class map - brute force:", np.round(diffs, 3))
    assert np.mean(np.abs(diffs)) < 0.1
    assert np.mean(diffs > 0.2) <= 0.1


def test_branch_grids_are_bounded_by_their_union_and_restrict_the_map(small_map):
    classes = small_map.branches()
    assert classes == sorted(BRANCH_NAMES)
    stack = np.stack([small_map.ri[f"print@{c}"] for c in classes])
    union = small_map.ri["print"]
    assert np.all(stack <= union + 1e-6)  # a class reaches a subset of the union's orientations
    assert np.all(stack.max(axis=0) <= union + 1e-6) and np.all(union <= stack.sum(axis=0) + 1e-6)
    assert np.any(stack.max(axis=0) < union - 1e-6)  # somewhere two classes reach different yaws
    r = small_map.restricted(classes[0])
    assert np.array_equal(r.ri["print"], small_map.ri[f"print@{classes[0]}"])
    assert np.array_equal(r.ri["all"], small_map.ri["all"]) and r.branches() == []
    assert r.settings["branch"] == classes[0] and small_map.restricted(None) is small_map
    p, b = np.array([[0.9, 0.0, 0.0]]), np.zeros((1, 3))
    assert r.ri_scalar(*p[0], *b[0]) == pytest.approx(float(r.ri_at(p, b)[0]))
    with pytest.raises(ValueError, match="no RI grid of branch class"):
        small_map.restricted("sideways")


def test_values_are_fractions_of_the_orientation_set(small_map):
    for which, n_dir in (("all", SMALL["n_directions_all"]), ("print", SMALL["n_directions_print"])):
        g = small_map.ri[which].astype(np.float64) * n_dir * SMALL["n_yaw"]
        assert np.all((g >= 0) & (g <= n_dir * SMALL["n_yaw"]))
        assert np.allclose(g, np.rint(g), atol=1e-4)
        assert 0 < small_map.stats[f"{which}.fraction_ri_positive"] < 1


def test_floor_in_front_is_printable_and_the_base_is_not(model, small_map):
    front = np.array([[model.base2arm[0, 3] + 0.35, 0.0, 0.03]])
    inside = np.array([[0.0, 0.0, 0.15]])
    assert small_map.ri_at(front, np.zeros((1, 3)))[0] > 0.4
    assert small_map.ri_at(inside, np.zeros((1, 3)))[0] == 0.0


def test_same_settings_same_map_whatever_the_chunking(model, small_map):
    other = build_reachability_map(model, MapSettings(**{**SMALL, "chunks": 5}))
    for which in ("all", "print"):
        assert np.array_equal(other.ri[which], small_map.ri[which])
        # the IK counts add up over the chunks, once per set
        assert other.stats[f"{which}.n_ik"] == small_map.stats[f"{which}.n_ik"] > 0
        assert 0 < small_map.stats[f"{which}.n_solved"] <= small_map.stats[f"{which}.n_targets"]


def test_planned_tasks_run_in_any_order_give_the_same_map(model, small_map):
    """The build's tasks draw their own seeds and share no state: run last first (one process,
    after the coal parts are loaded by a warm-up task), they give the map of a plain build."""
    from armstone.reach.build import call_task, plan_build, warm_up

    plan = plan_build(model, MapSettings(**SMALL))
    assert len(plan.tasks) == SMALL["chunks"]
    call_task((warm_up, str(model.urdf_path)))
    done = {i: call_task(plan.tasks[i]) for i in reversed(range(len(plan.tasks)))}
    rm = plan.finish(done[i] for i in range(len(plan.tasks)))
    assert rm.ri.keys() == small_map.ri.keys()
    for which in rm.ri:
        assert np.array_equal(rm.ri[which], small_map.ri[which])
    assert rm.stats == small_map.stats


def test_exact_contacts_only_add_reach_the_proxies_denied(model, small_map):
    """The proxies are conservative, so settling their contacts exactly clears false ones: RI may
    rise, where the proxies alone saw a contact that the hulls do not have."""
    proxies = build_reachability_map(model, MapSettings(**{**SMALL, "exact_collisions": False}))
    assert small_map.stats["print.n_exact"] > 0 and proxies.stats["print.n_exact"] == 0
    for which in ("all", "print"):
        d = small_map.ri[which].astype(np.float64) - proxies.ri[which]
        assert np.mean(d > 0) > 0.005  # false contacts cleared somewhere
        assert np.mean(d < 0) < 0.002  # (a different set of solutions kept can cost a voxel a yaw)


def test_diverse_seeds_take_distinct_branches_first():
    rng = np.random.default_rng(0)
    base = rng.uniform(-3, 3, (2, 6))
    # per target: 3 near-copies of branch 0 (the first differing only in the last joint), then branch 1
    cand = np.stack([base[0], base[0] + [0, 0, 0, 0, 0, 2.0], base[0] + 0.1, base[1], base[1] + 0.05, base[0] - 0.2])
    cand = np.stack([cand, cand[::-1]])  # a second target, other order
    got = diverse_seeds(cand, 3, 0.5)
    assert got.shape == (2, 3, 6)
    assert np.array_equal(got[0, 0], cand[0, 0]) and np.array_equal(got[0, 1], cand[0, 3])  # nearest, then branch 1
    assert np.array_equal(got[0, 2], cand[0, 1])  # no third branch: the nearest not taken fills the slot
    assert np.array_equal(got[1, 0], cand[1, 0]) and np.array_equal(got[1, 1], cand[1, 1])


def test_shared_seeds_hand_a_cell_its_missing_branches():
    rng = np.random.default_rng(1)
    a, b = rng.uniform(-2, 2, (2, 6))
    q = np.zeros((4, 2, 6))  # 2 cells x 2 directions, 2 slots
    ok = np.zeros((4, 2), dtype=bool)
    q[0, 0], ok[0, 0] = a, True  # cell 0: direction 0 found branch a, direction 1 found branch b
    q[1, 0], ok[1, 0] = b, True
    q[1, 1], ok[1, 1] = a + [0, 0, 0, 0, 0, 3.0], True  # ... and a turn of branch a: not missing there
    q[2, 0], ok[2, 0] = a, True  # cell 1: one branch only, nothing to share
    seeds, valid = shared_seeds(q, ok, 2, 2, 0.5)
    assert valid.tolist() == [[True, False], [False, False], [False, False], [False, False]]
    assert np.array_equal(seeds[0, 0], b)


def test_refuses_too_much_memory_before_work(model):
    with pytest.raises(InputError, match="resolution_m") as exc:
        build_reachability_map(model, MapSettings(resolution_m=0.025, memory_limit_bytes=10_000_000))
    assert exc.value.key == "resolution_m"


@pytest.fixture(scope="module")
def spec():
    return yaml.safe_load((ROOT / "configs" / "robot" / "armstone-legacy.yaml").read_text())


def _variant(spec, tmp_path, **edits):
    from armstone.robot.assemble import assemble_robot

    s = copy.deepcopy(spec)
    for path, value in edits.items():
        node = s
        *head, last = path.split("__")
        for k in head:
            node = node[k]
        node[last] = value
    return assemble_robot(s, tmp_path, config_dir=ROOT / "configs" / "robot")


def test_refuses_a_tilted_mount(spec, tmp_path):
    m = _variant(spec, tmp_path, mount__rpy_rad=[0.0, 0.3, 0.0], mount__xyz_m=[0.55, 0.0, 0.1])
    with pytest.raises(InputError, match="vertical"):
        build_reachability_map(m, MapSettings(**SMALL))


def test_refuses_a_tool_off_the_last_axis(spec, tmp_path):
    m = _variant(spec, tmp_path, tool__xyz_m=[0.03, 0.0, 0.12])
    with pytest.raises(InputError, match="last joint"):
        build_reachability_map(m, MapSettings(**SMALL))
