"""The work of one chunk of the map build: IK in the (r, z) half-plane, then a sweep in azimuth.

The arm turns about joint 1's vertical axis, and both orientation sets are invariant under that
turn, so a pose at azimuth ``phi`` is reachable iff the pose turned back to azimuth 0 is, with
``q1 + phi`` in place of ``q1`` -- as long as nothing that does *not* turn with joint 1 is in the
way. Those bodies are the arm's root link and the mobile base box ("static" bodies). So:

1. For every canonical cell ``(r_k, 0, z_j)`` and orientation direction, solve IK (batched DLS,
   seeded from nearby forward samples of distinct branches and random ones, then from the
   branches found for the cell's other directions), keep up to ``max_solutions`` distinct
   solutions that are free of contact between moving links, and flag those whose capsules could
   ever reach a static body at some azimuth ("risky").
2. For every voxel of the layer at azimuth ``phi``, a (direction, yaw) is reachable if one of its
   solutions has ``q1 + phi`` within joint 1's limits, the yaw within joint ``n``'s limits, and
   -- when risky -- no static contact once turned by ``phi``.

Each solution also carries its IK branch class (:mod:`armstone.robot.branches`; unchanged by the
azimuth turn), and the sweep keeps, beside the RI over all classes, the RI each class reaches on
its own: a controller that stays in one class while a layer prints can use only that one.

Yaw about the nozzle is the last joint's rotation (checked by the builder), so each solution's
reachable yaws are a bit mask over the ``n_yaw`` samples, and two solutions that differ only in
the last joint are the same solution.

Contacts are first checked on the capsule proxies; with ``ChunkJob.hulls`` every contact they
report (between moving links in step 1, with a static body in step 2) is settled by coal on the
convex parts (:class:`armstone.robot.hulls.HullSet`), so a contact counts only if placo's own
check would report it.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from armstone.robot.batch_ik import solve_axis_ik
from armstone.robot.branch_names import BRANCH_NAMES
from armstone.robot.branches import branch_classes_from_frames
from armstone.robot.hulls import unique_rows
from armstone.reach.orientations import yaw_angles, yaw_reference


@dataclass
class ChunkJob:
    """Everything one worker needs (pickled to it)."""

    kin: object  # ArmKinematics
    caps: object  # CapsuleSet
    q_lower: np.ndarray
    q_upper: np.ndarray
    yaw_sign: float  # +1 if the nozzle z is along the last joint's axis, -1 if against it
    layers: list[int]  # z indices of this chunk
    z_centres: np.ndarray  # (nz,) arm-frame voxel centre heights
    x_centres: np.ndarray  # (nx,)
    y_centres: np.ndarray  # (ny,)
    resolution_m: float
    cell_valid: np.ndarray  # (nr, nz) bool: cell can be reached at all
    directions: dict[str, np.ndarray]  # set -> (n_dir, 3) canonical directions
    seeds: dict[str, np.ndarray]  # set -> (n_targets_in_chunk, K, n) in the order of targets()
    n_yaw: int
    max_solutions: int
    ik: dict  # solve_axis_ik keyword arguments
    margin_m: float
    static_z: tuple[float, float]  # z range of the base box in the arm frame
    box_rho_min: float  # distance from joint 1's axis to the base box in the xy plane
    box_sector: tuple[float, float]  # (centre, half width) of the azimuths the box covers, rad
    tip_in_box_collides: bool  # the nozzle's proxy covers its tip, so a tip inside the box is a contact
    hulls: object | None = None  # HullSet: settle the proxies' contacts exactly (None: proxies alone)
    shared_seeds: int = 0  # further seeds per target: branches found for the cell's other directions
    seed_spread_rad: float = 0.5  # two solutions are one branch when no joint but the last differs more


def chunk_targets(job: ChunkJob, which: str) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Targets of a chunk, cell-major: ``(cell_r, cell_z)`` indices (t, 2), positions (t, 3), axes (t, 3)."""
    dirs = job.directions[which]
    cells = [(k, j) for j in job.layers for k in np.flatnonzero(job.cell_valid[:, j])]
    if not cells:
        return np.zeros((0, 2), int), np.zeros((0, 3)), np.zeros((0, 3))
    ck = np.array(cells, dtype=int)
    nd = len(dirs)
    idx = np.repeat(ck, nd, axis=0)
    pos = np.zeros((len(idx), 3))
    pos[:, 0] = idx[:, 0] * job.resolution_m
    pos[:, 2] = job.z_centres[idx[:, 1]]
    axes = np.tile(dirs, (len(ck), 1))
    return idx, pos, axes


def _wrap_ok(q: np.ndarray, lo: float, hi: float) -> np.ndarray:
    """Whether some ``q + 2 pi m`` lies in ``[lo, hi]``."""
    two_pi = 2.0 * np.pi
    m = np.ceil((lo - q) / two_pi)
    return q + m * two_pi <= hi + 1e-12


def swept_capsules(caps) -> tuple[np.ndarray, np.ndarray]:
    """Capsules whose contacts depend on azimuth (paired with the box or the root link's parts),
    and which of them are paired with the box. -> (u,) int, (u,) bool."""
    u = np.union1d(caps.box_capsules, caps.root_pairs[:, 0]).astype(int)
    return u, np.isin(u, caps.box_capsules)


def _box_relevant(job: ChunkJob, A: np.ndarray, B: np.ndarray) -> np.ndarray:
    """Which swept capsules could touch the base box at *some* azimuth (turning keeps z and rho).

    A, B: (..., u, 3) end points of the swept capsules -> (..., u) bool.
    """
    u, with_box = swept_capsules(job.caps)
    r = job.caps.radius[u] + job.margin_m
    zlo = np.minimum(A[..., 2], B[..., 2]) - r
    zhi = np.maximum(A[..., 2], B[..., 2]) + r
    rho = np.maximum(np.hypot(A[..., 0], A[..., 1]), np.hypot(B[..., 0], B[..., 1]))
    return (zlo < job.static_z[1]) & (zhi > job.static_z[0]) & (rho + r > job.box_rho_min) & with_box


def _azimuth_sectors(job: ChunkJob, A: np.ndarray, B: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Centre and half width of the azimuths each capsule covers (pi when it wraps the axis).

    A segment that keeps clear of the axis sees it under less than pi, between its end points'
    azimuths; the capsule's radius widens that by ``asin(r / rho_min)``. (..., k, 3) -> (..., k) x 2.
    """
    r = job.caps.radius[swept_capsules(job.caps)[0]] + job.margin_m
    ta, tb = np.arctan2(A[..., 1], A[..., 0]), np.arctan2(B[..., 1], B[..., 0])
    diff = (tb - ta + np.pi) % (2 * np.pi) - np.pi
    centre = ta + 0.5 * diff
    d = B[..., :2] - A[..., :2]
    t = np.clip(-np.sum(A[..., :2] * d, axis=-1) / np.maximum(np.sum(d * d, axis=-1), 1e-18), 0.0, 1.0)
    rho_min = np.linalg.norm(A[..., :2] + t[..., None] * d, axis=-1)
    with np.errstate(divide="ignore", invalid="ignore"):
        widen = np.arcsin(np.clip(r / np.maximum(rho_min, 1e-12), 0.0, 1.0))
    half = np.where(rho_min > r, 0.5 * np.abs(diff) + widen, np.pi)
    return centre, half


def _yaw_masks(job: ChunkJob, q: np.ndarray, R_tip: np.ndarray, axes: np.ndarray) -> np.ndarray:
    """Bit ``k`` set when yaw sample ``k`` is reachable by turning the last joint. -> (t,) uint64."""
    x_ref, y_ref = yaw_reference(axes)
    x = R_tip[:, :, 0]
    psi_s = np.arctan2(np.sum(x * y_ref, axis=1), np.sum(x * x_ref, axis=1))
    psi = yaw_angles(job.n_yaw)
    q_last = q[:, -1:] + job.yaw_sign * (psi[None, :] - psi_s[:, None])
    ok = _wrap_ok(q_last, job.q_lower[-1], job.q_upper[-1])
    bits = np.left_shift(np.uint64(1), np.arange(job.n_yaw, dtype=np.uint64))
    return np.bitwise_or.reduce(np.where(ok, bits[None, :], np.uint64(0)), axis=1)


def solve_targets(job: ChunkJob, which: str) -> dict[str, np.ndarray]:
    """IK with up to ``K`` seeds per target; distinct moving-collision-free solutions kept.

    Returns arrays over targets ``t`` and solution slots ``S``: ``q (t, S, n)``, ``ok (t, S)``,
    ``risky (t, S)``, ``root (t, S)`` (the revolved root capsule is touched: check the root's
    parts per azimuth), ``yaw (t, S)`` uint64, ``cls (t, S)`` int8 the branch class, ``A``/``B`` ``(t, S, u, 3)`` end points of the
    swept capsules at the canonical azimuth, ``rel (t, S, u)`` (which of them could reach the
    box), ``F (t, S, n + 1, 3, 4)`` the link frames, plus ``cell (t, 2)``, ``n_ik`` (IK problems
    solved) and ``n_exact`` (coal queries).
    """
    kin, caps = job.kin, job.caps
    cell, pos, axes = chunk_targets(job, which)
    swept, _ = swept_capsules(caps)
    root_mask = caps.root_pair_mask()
    own_pairs, root_pairs = caps.moving_pairs[~root_mask], caps.moving_pairs[root_mask]
    t, S, n, m = len(cell), job.max_solutions, kin.n, len(swept)
    out = {
        "cell": cell,
        "q": np.zeros((t, S, n)),
        "ok": np.zeros((t, S), dtype=bool),
        "risky": np.zeros((t, S), dtype=bool),
        "root": np.zeros((t, S), dtype=bool),
        "yaw": np.zeros((t, S), dtype=np.uint64),
        "cls": np.zeros((t, S), dtype=np.int8),
        "A": np.zeros((t, S, m, 3), dtype=np.float32),
        "B": np.zeros((t, S, m, 3), dtype=np.float32),
        "rel": np.zeros((t, S, m), dtype=bool),
        "sec_c": np.zeros((t, S, m), dtype=np.float32),
        "sec_w": np.zeros((t, S, m), dtype=np.float32),
        "F": np.zeros((t, S, n + 1, 3, 4)),
    }
    count = np.zeros(t, dtype=int)
    safe = np.zeros(t, dtype=bool)  # has a solution that is not risky: nothing more to find
    stats = {"n_ik": 0, "n_exact": 0}

    def attempt(todo: np.ndarray, q0: np.ndarray) -> None:
        """Solve targets ``todo`` from seeds ``q0`` and keep each new, contact-free solution."""
        stats["n_ik"] += len(todo)
        q, conv = solve_axis_ik(kin, pos[todo], axes[todo], q0, job.q_lower, job.q_upper, **job.ik)
        todo, q = todo[conv], q[conv]
        if len(todo) == 0:
            return
        links = kin.fk_links(q)
        A, B = caps.endpoints(links)
        obb = caps.boxes(links)
        contact = caps.moving_contact(A, B, job.margin_m, own_pairs, obb=obb)
        if job.hulls is not None:
            contact, tests = job.hulls.settle_moving(caps, links, A, B, obb, contact, job.margin_m, own_pairs)
            stats["n_exact"] += tests
        free = ~contact
        todo, q, A, B, links = todo[free], q[free], A[free], B[free], links[free]
        if len(todo) == 0:
            return
        # distinct from solutions found already (angles compared modulo 2 pi); the last joint is
        # left out: it only turns the nozzle about its axis, and every yaw it reaches is in the mask
        prev = out["q"][todo]
        diff = np.abs((q[:, None, :-1] - prev[:, :, :-1] + np.pi) % (2 * np.pi) - np.pi).max(axis=2)
        dup = np.any((diff < 0.05) & out["ok"][todo], axis=1)
        keep = ~dup
        todo, q, A, B, links = todo[keep], q[keep], A[keep], B[keep], links[keep]
        slot = count[todo]
        out["q"][todo, slot] = q
        out["ok"][todo, slot] = True
        kb = swept
        rel = _box_relevant(job, A[:, kb], B[:, kb])
        root = caps.moving_contact(A, B, job.margin_m, root_pairs)
        risky = np.any(rel, axis=1) | root
        out["risky"][todo, slot] = risky
        out["root"][todo, slot] = root
        out["rel"][todo, slot] = rel
        out["yaw"][todo, slot] = _yaw_masks(job, q, links[:, -1, :3, :3], axes[todo])
        out["cls"][todo, slot] = branch_classes_from_frames(q, links)
        out["sec_c"][todo, slot], out["sec_w"][todo, slot] = _azimuth_sectors(job, A[:, kb], B[:, kb])
        out["F"][todo, slot] = links[:, :, :3, :]
        out["A"][todo, slot] = A[:, kb]
        out["B"][todo, slot] = B[:, kb]
        count[todo] += 1
        safe[todo[~risky]] = True

    seeds = job.seeds[which]
    for k in range(seeds.shape[1]):
        todo = np.flatnonzero(~safe & (count < S))
        if len(todo) == 0:
            break
        attempt(todo, seeds[todo, k])
    if job.shared_seeds > 0 and len(cell):
        # branches found for the other directions of the same cell, for the targets still short of one
        shared, valid = shared_seeds(out["q"], out["ok"], len(job.directions[which]), job.shared_seeds,
                                     job.seed_spread_rad)
        for k in range(shared.shape[1]):
            todo = np.flatnonzero(~safe & (count < S) & valid[:, k])
            if len(todo):
                attempt(todo, shared[todo, k])
    out["n_ik"] = np.array(stats["n_ik"])
    out["n_exact"] = np.array(stats["n_exact"])
    return out


def shared_seeds(q: np.ndarray, ok: np.ndarray, n_dir: int, k: int, spread_rad: float) -> tuple[np.ndarray, np.ndarray]:
    """Seeds for each target from the solutions found for the other directions of its cell.

    The directions of one cell are near one another (all of them, for the print cone), and an IK
    branch found for one is usually there for the rest; a branch that the seeds of a target
    missed is handed to it this way. Per cell, the solutions of all its directions are reduced
    to one per branch (greedily, in target order: two solutions are one branch when no joint but
    the last differs by more than ``spread_rad``, modulo 2 pi); a target gets, in that order, up
    to ``k`` branches none of its own solutions belongs to.

    Parameters
    ----------
    q : ndarray, shape (t, S, n)
        Solutions per target, targets cell-major (``n_dir`` consecutive targets a cell).
    ok : ndarray of bool, shape (t, S)
    n_dir, k : int
    spread_rad : float

    Returns
    -------
    seeds : ndarray, shape (t, k, n)
    valid : ndarray of bool, shape (t, k)
    """
    t, _, n = q.shape
    seeds = np.zeros((t, k, n))
    valid = np.zeros((t, k), dtype=bool)

    def far(a: np.ndarray, b: np.ndarray) -> np.ndarray:  # (..., n) x (..., n) -> (...) other branch
        return np.abs((a[..., :-1] - b[..., :-1] + np.pi) % (2 * np.pi) - np.pi).max(axis=-1) > spread_rad

    for c0 in range(0, t, n_dir):
        qc = q[c0:c0 + n_dir].reshape(-1, n)[ok[c0:c0 + n_dir].ravel()]
        if len(qc) < 2:
            continue
        close = ~far(qc[:, None, :], qc[None, :, :])  # (p, p)
        covered = np.zeros(len(qc), dtype=bool)
        reps = []
        for j in range(len(qc)):
            if not covered[j]:
                reps.append(j)
                covered |= close[j]
        if len(reps) < 2:
            continue
        R = qc[reps]  # (b, n)
        own = q[c0:c0 + n_dir]  # (d, S, n)
        missing = np.all(far(R[None, :, None, :], own[:, None, :, :]) | ~ok[c0:c0 + n_dir, None, :], axis=2)  # (d, b)
        for d in range(missing.shape[0]):
            idx = np.flatnonzero(missing[d])[:k]
            seeds[c0 + d, :len(idx)] = R[idx]
            valid[c0 + d, :len(idx)] = True
    return seeds, valid


def _turned_boxes(caps, capsules: np.ndarray, F: np.ndarray, c: np.ndarray, s: np.ndarray,
                  per_item: bool = False) -> tuple[np.ndarray, np.ndarray]:
    """Oriented boxes of capsules from stored link frames, turned about z.

    Parameters
    ----------
    capsules : ndarray of int, shape (k,) or (u,)
        One capsule per item when ``per_item`` (``F`` has ``k`` rows), else the same ``u``
        capsules for every item.
    F : ndarray, shape (k, n + 1, 3, 4)
        Link frames ``[R | p]`` at the canonical azimuth.
    c, s : ndarray, shape (k,)
        Cosine and sine of each item's azimuth.

    Returns
    -------
    C : ndarray, shape (k, 3) or (k, u, 3)
    R : ndarray, shape (k, 3, 3) or (k, u, 3, 3)
    """
    F = F.astype(np.float64)
    k = F.shape[0]
    frame = caps.frame[capsules]
    if per_item:
        G = F[np.arange(k), frame]  # (k, 3, 4)
        Rl, pl = G[..., :3], G[..., 3]
        C = np.einsum("kij,kj->ki", Rl, caps.obb_c[capsules]) + pl
        Rb = Rl @ caps.obb_R[capsules]
    else:
        G = F[:, frame]  # (k, u, 3, 4)
        Rl, pl = G[..., :3], G[..., 3]
        C = np.einsum("kuij,uj->kui", Rl, caps.obb_c[capsules]) + pl
        Rb = np.einsum("kuij,ujl->kuil", Rl, caps.obb_R[capsules])
    cs = c.reshape((k,) + (1,) * (C.ndim - 2))
    sn = s.reshape((k,) + (1,) * (C.ndim - 2))
    Cx, Cy = C[..., 0].copy(), C[..., 1].copy()
    C[..., 0], C[..., 1] = cs * Cx - sn * Cy, sn * Cx + cs * Cy
    cs3, sn3 = cs[..., None], sn[..., None]
    Rx, Ry = Rb[..., 0, :].copy(), Rb[..., 1, :].copy()  # rows x and y of every column
    Rb[..., 0, :], Rb[..., 1, :] = cs3 * Rx - sn3 * Ry, sn3 * Rx + cs3 * Ry
    return C, Rb


def sweep_layers(job: ChunkJob, which: str, sol: dict[str, np.ndarray],
                 counter: list[int] | None = None) -> tuple[np.ndarray, np.ndarray]:
    """RI of every voxel of the chunk's layers, over all branch classes and per class.

    Returns
    -------
    ri : ndarray, shape (len(layers), nx, ny), float32
    ri_class : ndarray, shape (len(BRANCH_NAMES), len(layers), nx, ny), float32
        The RI each branch class reaches alone (``ri`` is that of their union, at least their max).

    ``counter`` (when given) is increased by the number of static-body checks made (``[0]``)
    and of part pairs handed to coal to settle the proxies' contacts (``[1]``).
    """
    caps = job.caps
    swept, _ = swept_capsules(caps)
    nd = len(job.directions[which])
    nr = job.cell_valid.shape[0]
    X, Y = np.meshgrid(job.x_centres, job.y_centres, indexing="ij")
    rho, phi = np.hypot(X, Y), np.arctan2(Y, X)
    kr = np.rint(rho / job.resolution_m).astype(int)
    # target index of (cell, direction 0) for each cell of the chunk
    first = {(int(c[0]), int(c[1])): i * nd for i, c in enumerate(sol["cell"][::nd])}
    out = np.zeros((len(job.layers), len(job.x_centres), len(job.y_centres)), dtype=np.float32)
    n_cls = len(BRANCH_NAMES)
    out_cls = np.zeros((n_cls,) + out.shape, dtype=np.float32)
    full = job.n_yaw * nd
    self_checks = counter if counter is not None else [0, 0]
    for li, j in enumerate(job.layers):
        vi, vj = np.nonzero(kr < nr)
        sel = np.array([(k, j) in first for k in kr[vi, vj]], dtype=bool) if len(vi) else np.zeros(0, bool)
        vi, vj = vi[sel], vj[sel]
        if len(vi) == 0:
            continue
        if job.tip_in_box_collides:
            # the tip lies within res/2 of the voxel centre: a centre deeper than that in the box
            # puts the tip, hence the nozzle's capsule, inside the base box
            P = np.stack([X[vi, vj], Y[vi, vj], np.full(len(vi), job.z_centres[j])], axis=1)
            Rt, t = caps.arm2box[:3, :3], caps.arm2box[:3, 3]
            local = np.abs((P - t) @ Rt)
            inside = np.all(local < caps.box_half - 0.5 * job.resolution_m, axis=1)
            vi, vj = vi[~inside], vj[~inside]
            if len(vi) == 0:
                continue
        base = np.array([first[(k, j)] for k in kr[vi, vj]])
        ph = phi[vi, vj]
        tgt = base[:, None] + np.arange(nd)[None, :]  # (v, d)
        ok = sol["ok"][tgt]  # (v, d, S)
        q1 = sol["q"][tgt][..., 0] + ph[:, None, None]
        ok &= _wrap_ok(q1, job.q_lower[0], job.q_upper[0])
        risky = sol["risky"][tgt]
        yaw = sol["yaw"][tgt]
        cls = sol["cls"][tgt].astype(np.intp)  # (v, d, S)
        safe_yaw = np.where(ok & ~risky, yaw, np.uint64(0))
        masks = np.zeros((n_cls,) + yaw.shape[:2], dtype=np.uint64)  # per class (c, v, d)
        for c in range(n_cls):
            masks[c] = np.bitwise_or.reduce(np.where(cls == c, safe_yaw, np.uint64(0)), axis=2)
        vv, dd = np.meshgrid(np.arange(yaw.shape[0]), np.arange(yaw.shape[1]), indexing="ij")
        for slot in range(yaw.shape[2]):
            # check a risky solution only where it would add yaws its class does not reach already
            own = masks[cls[:, :, slot], vv, dd]
            need = ok[:, :, slot] & risky[:, :, slot] & ((yaw[:, :, slot] & ~own) != 0)
            v_idx, d_idx = np.nonzero(need)
            if len(v_idx) == 0:
                continue
            t_idx = tgt[v_idx, d_idx]
            hit = np.zeros(len(t_idx), dtype=bool)
            rooted = np.flatnonzero(sol["root"][t_idx, slot])
            for lo in range(0, len(rooted), 8192):
                it = rooted[lo:lo + 8192]
                c, sn = np.cos(ph[v_idx[it]])[:, None], np.sin(ph[v_idx[it]])[:, None]
                P = []
                for key in ("A", "B"):
                    E = sol[key][t_idx[it], slot].astype(np.float64)
                    x = E[..., 0].copy()
                    E[..., 0] = c * x - sn * E[..., 1]
                    E[..., 1] = sn * x + c * E[..., 1]
                    P.append(E)
                obb = _turned_boxes(caps, swept, sol["F"][t_idx[it], slot], c[:, 0], sn[:, 0])
                if job.hulls is None:
                    hit[it] = caps.root_contact(P[0], P[1], job.margin_m, capsules=swept, obb=obb)
                    continue
                rows, cols, roots = caps.root_touches(P[0], P[1], job.margin_m, capsules=swept, obb=obb)
                part_a = job.hulls.capsule_part[swept[cols]]
                part_b = job.hulls.root_capsule_part[roots]
                pk = unique_rows(rows, part_a, part_b)  # (item, part, root part)
                F = sol["F"][t_idx[it[pk[:, 0]]], slot]
                turn = ph[v_idx[it[pk[:, 0]]]]
                touch, n = job.hulls.collide(pk[:, 1], job.hulls.placements(pk[:, 1], F, turn), pk[:, 2],
                                             job.hulls.placements(pk[:, 2], F), job.margin_m, group=pk[:, 0])
                hit[it[pk[touch, 0]]] = True
                self_checks[1] += n
            item, cap = np.nonzero(sol["rel"][t_idx, slot] & ~hit[:, None])
            # only capsules whose azimuths, turned by phi, meet the box's sector
            off = sol["sec_c"][t_idx[item], slot, cap] + ph[v_idx[item]] - job.box_sector[0]
            off = np.abs((off + np.pi) % (2 * np.pi) - np.pi)
            near = off <= sol["sec_w"][t_idx[item], slot, cap] + job.box_sector[1] + 1e-6
            item, cap = item[near], cap[near]
            radius = caps.radius[swept]
            for lo in range(0, len(item), 16384):
                it, cp = item[lo:lo + 16384], cap[lo:lo + 16384]
                c, sn = np.cos(ph[v_idx[it]]), np.sin(ph[v_idx[it]])
                P = []
                for key in ("A", "B"):
                    E = sol[key][t_idx[it], slot, cp].astype(np.float64)
                    x = E[:, 0].copy()
                    E[:, 0] = c * x - sn * E[:, 1]
                    E[:, 1] = sn * x + c * E[:, 1]
                    P.append(E)
                # the cheap slab test first: the boxes are turned for the capsules it keeps only
                # (box_contact_each repeats it on them, with the same result)
                cand = caps.box_slab_hits(P[0], P[1], radius[cp], job.margin_m)
                it, cp, c, sn, P = it[cand], cp[cand], c[cand], sn[cand], [P[0][cand], P[1][cand]]
                if len(it) == 0:
                    continue
                Cb, Rb = _turned_boxes(caps, swept[cp], sol["F"][t_idx[it], slot], c, sn, per_item=True)
                if job.hulls is None:
                    touch = caps.box_contact_each(P[0], P[1], radius[cp], job.margin_m, group=it,
                                                  obb=(Cb, Rb), half=caps.obb_h[swept[cp]])
                    hit[it[touch]] = True
                    continue
                touch = caps.box_contact_each(P[0], P[1], radius[cp], job.margin_m, obb=(Cb, Rb),
                                              half=caps.obb_h[swept[cp]])
                touch &= ~hit[it]  # items found in contact already (in an earlier block)
                pk = unique_rows(it[touch], job.hulls.capsule_part[swept[cp[touch]]])  # (item, part)
                F = sol["F"][t_idx[pk[:, 0]], slot]
                got, n = job.hulls.box_contact_any(pk[:, 1], F, ph[v_idx[pk[:, 0]]], pk[:, 0], job.margin_m)
                hit[pk[got, 0]] = True
                self_checks[1] += n
            clear = ~hit
            self_checks[0] += len(t_idx)
            vc, dc = v_idx[clear], d_idx[clear]
            masks[cls[vc, dc, slot], vc, dc] |= yaw[vc, dc, slot]
        out[li, vi, vj] = np.bitwise_count(np.bitwise_or.reduce(masks, axis=0)).sum(axis=1) / full
        out_cls[:, li, vi, vj] = np.bitwise_count(masks).sum(axis=2) / full
    return out, out_cls


def run_chunk(job: ChunkJob) -> dict[str, object]:
    """Solve and sweep one chunk for both sets: RI slices and counts (module-level: it pickles)."""
    result: dict[str, object] = {"layers": list(job.layers)}
    for which in job.directions:
        sol = solve_targets(job, which)
        checks = [0, 0]
        result[which], result[f"{which}.classes"] = sweep_layers(job, which, sol, checks)
        result[f"{which}.n_static_checks"] = checks[0]
        result[f"{which}.n_exact"] = int(sol["n_exact"]) + checks[1]
        result[f"{which}.n_ik"] = int(sol["n_ik"])
        result[f"{which}.n_targets"] = int(len(sol["cell"]))
        result[f"{which}.n_solved"] = int(np.count_nonzero(sol["ok"].any(axis=1)))
    return result
