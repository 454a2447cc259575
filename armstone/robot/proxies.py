"""Capsule proxies of the links, for self-collision checks on millions of configurations in numpy.

Each ``<collision>`` element of a link (a convex part, once the assembler has split V-HACD
meshes; its convex hull is what placo and pinocchio check) is cut into ``segments`` slabs along
its principal axis, and each slab gets the tightest capsule along that axis that encloses it, so
a proxy never misses a contact the hull has (it may report some the hull does not). The mobile
base stays an exact box.

Bodies fall in two groups, which the reachability map treats differently:

- links that turn with joint 1 (every child of a joint, and the nozzle), and the arm's root link,
  whose proxy is the solid of revolution of its hull about joint 1's axis (one vertical capsule),
  so that no contact among them depends on joint 1's angle;
- the *base box*, fixed in the base frame, which does.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from armstone.robot.distance import (
    obb_overlap,
    segment_box_distance,
    segment_hits_expanded_box,
    segment_segment_distance,
)

if TYPE_CHECKING:
    from armstone.robot.kinematics import ArmKinematics
    from armstone.robot.model import RobotModel


def _enclosing_circle(uv: np.ndarray, iters: int = 300) -> np.ndarray:
    """Centre of a near-minimal circle enclosing 2-D points (Badoiu-Clarkson). (k, 2) -> (2,)."""
    c = 0.5 * (uv.min(axis=0) + uv.max(axis=0))
    for i in range(1, iters + 1):
        far = uv[np.argmax(np.sum((uv - c) ** 2, axis=1))]
        c = c + (far - c) / (i + 1)
    return c


def _slab_points(hull, axis: np.ndarray, t_lo: float, t_hi: float) -> np.ndarray:
    """Vertices of the hull cut to ``t_lo <= x . axis <= t_hi``: inner vertices plus edge cuts."""
    v = np.asarray(hull.vertices)
    t = v @ axis
    pts = [v[(t >= t_lo - 1e-12) & (t <= t_hi + 1e-12)]]
    e = np.asarray(hull.edges_unique)
    ta, tb = t[e[:, 0]], t[e[:, 1]]
    for c in (t_lo, t_hi):
        cross = (ta - c) * (tb - c) < 0
        if np.any(cross):
            w = ((c - ta[cross]) / (tb[cross] - ta[cross]))[:, None]
            pts.append(v[e[cross, 0]] + w * (v[e[cross, 1]] - v[e[cross, 0]]))
    return np.concatenate(pts)


def revolved_capsule(points: np.ndarray) -> tuple[np.ndarray, np.ndarray, float]:
    """The tightest capsule on the z axis enclosing ``points`` turned through every angle about z.

    Its contact with anything that turns about z does not depend on the turn. (k, 3) -> a, b, r.
    """
    d = np.hypot(points[:, 0], points[:, 1])
    r = float(d.max()) + 1e-6
    reach = np.sqrt(np.maximum(r * r - d * d, 0.0))
    t_start, t_end = float(np.max(points[:, 2] - reach)), float(np.min(points[:, 2] + reach))
    t_a, t_b = (t_end, t_start) if t_end <= t_start else ((t_start + t_end) / 2,) * 2
    return np.array([0.0, 0.0, t_a]), np.array([0.0, 0.0, t_b]), r


def fit_obb(points: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """An oriented box enclosing ``points`` (k, 3): the smaller of the principal-axis box and the
    axis-aligned one. Returns centre (3,), axes as columns (3, 3), half extents (3,)."""
    best = None
    centred = points - points.mean(axis=0)
    pca = np.linalg.eigh(centred.T @ centred)[1]
    if np.linalg.det(pca) < 0:
        pca[:, 0] *= -1
    for R in (pca, np.eye(3)):
        local = points @ R
        lo, hi = local.min(axis=0), local.max(axis=0)
        vol = float(np.prod(hi - lo))
        if best is None or vol < best[0]:
            best = (vol, R @ (0.5 * (lo + hi)), R, 0.5 * (hi - lo) + 1e-6)
    return best[1], best[2], best[3]


def fit_capsules(points: np.ndarray, segments: int) -> list[tuple[np.ndarray, np.ndarray, float]]:
    """Capsules along the principal axis enclosing the convex hull of ``points`` (shape (k, 3)).

    Returns
    -------
    list of (a (3,), b (3,), radius)
    """
    return [c[:3] for c in _fit_capsules_obbs(points, segments)]


def _fit_capsules_obbs(points: np.ndarray, segments: int) -> list[tuple]:
    """:func:`fit_capsules` plus the enclosing oriented box of each slab: (a, b, r, centre, axes, half)."""
    import trimesh

    hull = trimesh.Trimesh(points).convex_hull if len(points) >= 4 else None
    if hull is None or hull.volume <= 0:
        c = points.mean(axis=0)
        return [(c, c, float(np.max(np.linalg.norm(points - c, axis=1))), *fit_obb(points))]
    v = np.asarray(hull.vertices)
    centred = v - v.mean(axis=0)
    axis = np.linalg.eigh(centred.T @ centred)[1][:, -1]
    basis = np.linalg.svd(np.eye(3) - np.outer(axis, axis))[0][:, :2]  # two unit vectors _|_ axis
    t = v @ axis
    cuts = np.linspace(t.min(), t.max(), segments + 1)
    out = []
    for lo, hi in zip(cuts[:-1], cuts[1:]):
        p = _slab_points(hull, axis, lo, hi)
        uv = p @ basis
        c = _enclosing_circle(uv)
        d = np.linalg.norm(uv - c, axis=1)
        r = float(d.max()) + 1e-6
        tp = p @ axis
        reach = np.sqrt(np.maximum(r * r - d * d, 0.0))
        t_start = float(np.max(tp - reach))  # every point within r of [t_a, t_b] needs
        t_end = float(np.min(tp + reach))  # t_a <= tp + reach and t_b >= tp - reach
        t_a, t_b = (t_end, t_start) if t_end <= t_start else ((t_start + t_end) / 2,) * 2
        base = basis @ c
        out.append((base + t_a * axis, base + t_b * axis, r, *fit_obb(p)))
    return out


@dataclass
class CapsuleSet:
    """Capsule proxies of a robot's links and the pairs to check.

    Attributes
    ----------
    link : list of str, length m
        Link of each capsule.
    frame : ndarray of int, shape (m,)
        Which frame of :meth:`ArmKinematics.fk_links` carries it (``n`` = the nozzle), or ``-1``
        for the arm's root link (fixed in the arm frame, revolved about joint 1).
    a, b : ndarray, shape (m, 3)
        Segment end points in the link frame.
    radius : ndarray, shape (m,)
    moving_pairs : ndarray of int, shape (p, 2)
        Capsule pairs to check among the arm's links (root link included).
    box_capsules : ndarray of int, shape (k,)
        Moving capsules checked against the base box.
    arm2box : ndarray, shape (4, 4)
        The base box's centre frame in the arm frame.
    box_half : ndarray, shape (3,)
        The base box's half extents.
    root_a, root_b : ndarray, shape (r, 3)
        Capsules of the root link's parts as they are (not revolved), in the arm frame.
    root_radius : ndarray, shape (r,)
    root_pairs : ndarray of int, shape (q, 2)
        (capsule, root part) pairs: the exact check behind the revolved root capsule.
    obb_c, obb_R, obb_h : ndarray, shapes (m, 3), (m, 3, 3), (m, 3)
        An oriented box enclosing the same part as each capsule (link frame): a contact needs
        both enclosures to touch, which is still never less than the hull's contacts, and much
        tighter than either alone for the chunky V-HACD parts.
    root_obb_c, root_obb_R, root_obb_h : ndarray
        The same for the root link's parts (arm frame).
    part, root_part : ndarray of int, shapes (m,) and (r,)
        Which convex part of its link (the index of the ``<collision>`` element among the link's
        parts) each capsule encloses; ``-1`` for the revolved root capsule, which stands for all.
    """

    link: list[str]
    frame: np.ndarray
    a: np.ndarray
    b: np.ndarray
    radius: np.ndarray
    moving_pairs: np.ndarray
    box_capsules: np.ndarray
    arm2box: np.ndarray
    box_half: np.ndarray
    root_a: np.ndarray
    root_b: np.ndarray
    root_radius: np.ndarray
    root_pairs: np.ndarray
    obb_c: np.ndarray
    obb_R: np.ndarray
    obb_h: np.ndarray
    root_obb_c: np.ndarray
    root_obb_R: np.ndarray
    root_obb_h: np.ndarray
    part: np.ndarray
    root_part: np.ndarray

    @classmethod
    def from_model(
        cls, model: RobotModel, kin: ArmKinematics, segments: int = 2, n_samples: int = 500,
        always_fraction: float = 0.95, seed: int = 0,
    ) -> CapsuleSet:
        """Fit proxies to the model's collision geometry and map its collision pairs onto them.

        A moving capsule pair that touches in at least ``always_fraction`` of ``n_samples`` random
        configurations is an artefact of the proxies (the model's own pairs never touch that
        often, see :func:`armstone.robot.collision_pairs.find_collision_pairs`): e.g. the nozzle
        cylinder's round cap reaching back through the thin flange into the wrist, a distance
        only the last joint changes, which turns the cylinder about its own axis. Such pairs are
        dropped.
        """
        from armstone.robot.collision_pairs import collision_parts
        from armstone.robot.rotations import invert_transform
        from armstone.robot.urdf import parse_urdf

        tree = parse_urdf(model.urdf_path)
        frames = {name: i for i, name in enumerate(kin.link_names)}
        frames[model.nozzle_link] = kin.n
        frames[model.arm_base_link] = -1
        link, frame, A, B, R, OC, OR, OH, part = [], [], [], [], [], [], [], [], []
        root_fits: list[tuple] = []
        root_part: list[int] = []
        for name, idx in frames.items():
            parts = collision_parts(tree.links[name], model.urdf_path, [])
            if not parts:
                continue
            fits = [(k, *f) for k, pts in enumerate(parts) for f in _fit_capsules_obbs(pts, segments)]
            if idx == -1:  # revolved: no box can stand for it, so it has an infinite one
                root_fits = [f[1:] for f in fits]
                root_part = [f[0] for f in fits]
                fits = [(-1, *revolved_capsule(np.concatenate(parts)), np.zeros(3), np.eye(3), np.full(3, np.inf))]
            for k, a, b, r, oc, orot, oh in fits:
                part.append(k)
                link.append(name)
                frame.append(idx)
                A.append(a)
                B.append(b)
                R.append(r)
                OC.append(oc)
                OR.append(orot)
                OH.append(oh)
        frame_arr = np.array(frame)
        by_link: dict[str, list[int]] = {}
        for i, name in enumerate(link):
            by_link.setdefault(name, []).append(i)
        moving, box, root_pairs = [], set(), []
        for la, lb in model.collision_pairs:
            if model.base_link in (la, lb):
                other = lb if la == model.base_link else la
                if other in by_link and frames.get(other, -1) >= 0:
                    box.update(by_link[other])
                continue
            if la not in by_link or lb not in by_link:
                continue
            for i in by_link[la]:
                for j in by_link[lb]:
                    if frame_arr[i] >= 0 or frame_arr[j] >= 0:
                        moving.append((i, j))
                        if frame_arr[i] < 0 or frame_arr[j] < 0:
                            mover = i if frame_arr[i] >= 0 else j
                            root_pairs.extend((mover, k) for k in range(len(root_fits)))
        arm2box = invert_transform(model.base2arm) @ model.base2box_centre()
        out = cls(
            link=link,
            frame=frame_arr,
            a=np.array(A),
            b=np.array(B),
            radius=np.array(R),
            moving_pairs=np.array(moving, dtype=int).reshape(-1, 2),
            box_capsules=np.array(sorted(box), dtype=int),
            arm2box=arm2box,
            box_half=0.5 * model.base_body_size_m(),
            root_a=np.array([f[0] for f in root_fits]).reshape(-1, 3),
            root_b=np.array([f[1] for f in root_fits]).reshape(-1, 3),
            root_radius=np.array([f[2] for f in root_fits]),
            root_pairs=np.array(sorted(set(root_pairs)), dtype=int).reshape(-1, 2),
            obb_c=np.array(OC), obb_R=np.array(OR), obb_h=np.array(OH),
            root_obb_c=np.array([f[3] for f in root_fits]).reshape(-1, 3),
            root_obb_R=np.array([f[4] for f in root_fits]).reshape(-1, 3, 3),
            root_obb_h=np.array([f[5] for f in root_fits]).reshape(-1, 3),
            part=np.array(part, dtype=int), root_part=np.array(root_part, dtype=int),
        )
        if len(out.moving_pairs) and n_samples > 0:
            q = np.random.default_rng(seed).uniform(model.q_lower, model.q_upper, (n_samples, kin.n))
            A, B = out.endpoints(kin.fk_links(q))
            i, j = out.moving_pairs[:, 0], out.moving_pairs[:, 1]
            d = segment_segment_distance(A[:, i], B[:, i], A[:, j], B[:, j])
            rate = np.mean(d < out.radius[i] + out.radius[j], axis=0)
            out.moving_pairs = out.moving_pairs[rate < always_fraction]
        return out

    def endpoints(self, arm2link: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Capsule end points in the arm frame.

        Parameters
        ----------
        arm2link : ndarray, shape (..., n + 1, 4, 4)
            :meth:`ArmKinematics.fk_links`.

        Returns
        -------
        A, B : ndarray, shape (..., m, 3)
        """
        batch = arm2link.shape[:-3]
        L = arm2link.reshape((-1,) + arm2link.shape[-3:])
        N, m = L.shape[0], len(self.link)
        if N > 8192:
            parts = [self.endpoints(L[k:k + 8192]) for k in range(0, N, 8192)]
            return (np.concatenate([p[0] for p in parts]).reshape(batch + (m, 3)),
                    np.concatenate([p[1] for p in parts]).reshape(batch + (m, 3)))
        A = np.empty((N, m, 3))
        B = np.empty((N, m, 3))
        for k in range(m):
            f = self.frame[k]
            if f < 0:
                A[:, k], B[:, k] = self.a[k], self.b[k]
                continue
            R = L[:, f, :3, :3].reshape(N * 3, 3)
            p = L[:, f, :3, 3]
            A[:, k] = (R @ self.a[k]).reshape(N, 3) + p
            B[:, k] = (R @ self.b[k]).reshape(N, 3) + p
        return A.reshape(batch + (m, 3)), B.reshape(batch + (m, 3))

    def boxes(self, arm2link: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Centres and axes of the capsules' oriented boxes in the arm frame.

        (..., n + 1, 4, 4) -> C (..., m, 3), R (..., m, 3, 3); half extents are :attr:`obb_h`.
        """
        batch = arm2link.shape[:-3]
        L = arm2link.reshape((-1,) + arm2link.shape[-3:])
        N, m = L.shape[0], len(self.link)
        C = np.empty((N, m, 3))
        R = np.empty((N, m, 3, 3))
        for k in range(m):
            f = self.frame[k]
            if f < 0:
                C[:, k], R[:, k] = self.obb_c[k], self.obb_R[k]
                continue
            Rl = L[:, f, :3, :3]
            C[:, k] = (Rl.reshape(N * 3, 3) @ self.obb_c[k]).reshape(N, 3) + L[:, f, :3, 3]
            R[:, k] = (Rl.reshape(N * 3, 3) @ self.obb_R[k]).reshape(N, 3, 3)
        return C.reshape(batch + (m, 3)), R.reshape(batch + (m, 3, 3))

    def root_pair_mask(self) -> np.ndarray:
        """Which of :attr:`moving_pairs` involve the (revolved) root capsule. (p,) bool."""
        return np.any(self.frame[self.moving_pairs] < 0, axis=1)

    def moving_contact(self, A: np.ndarray, B: np.ndarray, margin_m: float = 0.0,
                       pairs: np.ndarray | None = None, obb: tuple[np.ndarray, np.ndarray] | None = None) -> np.ndarray:
        """Whether any pair of the arm's capsules touches. A, B (..., m, 3) -> (...) bool.

        ``pairs`` (default :attr:`moving_pairs`) selects the capsule pairs to check; with ``obb``
        (:meth:`boxes`), a pair touches only if its oriented boxes overlap too.
        """
        batch = A.shape[:-2]
        hit = np.zeros(int(np.prod(batch, dtype=int)), dtype=bool)
        hit[self.moving_touches(A, B, margin_m, pairs, obb)[0]] = True
        return hit.reshape(batch)

    def moving_touches(self, A: np.ndarray, B: np.ndarray, margin_m: float = 0.0,
                       pairs: np.ndarray | None = None,
                       obb: tuple[np.ndarray, np.ndarray] | None = None) -> tuple[np.ndarray, np.ndarray]:
        """The touching capsule pairs behind :meth:`moving_contact`.

        Returns
        -------
        rows : ndarray of int, shape (h,)
            Configuration (flat index over the leading axes of ``A``) of each touch.
        cols : ndarray of int, shape (h,)
            Row of ``pairs`` (default :attr:`moving_pairs`) that touches there.
        """
        if pairs is None:
            pairs = self.moving_pairs
        A2 = A.reshape((-1,) + A.shape[-2:])
        B2 = B.reshape((-1,) + B.shape[-2:])
        O = None if obb is None else (obb[0].reshape(A2.shape), obb[1].reshape(A2.shape + (3,)))
        if A2.shape[0] > 8192:  # blocks keep the pair arrays in cache
            got = [self.moving_touches(A2[k:k + 8192], B2[k:k + 8192], margin_m, pairs,
                                       None if O is None else (O[0][k:k + 8192], O[1][k:k + 8192]))
                   for k in range(0, A2.shape[0], 8192)]
            return (np.concatenate([g[0] + k for g, k in zip(got, range(0, A2.shape[0], 8192))]),
                    np.concatenate([g[1] for g in got]))
        none = np.zeros(0, dtype=int)
        if len(pairs) == 0:
            return none, none
        i, j = pairs[:, 0], pairs[:, 1]
        reach = self.radius[i] + self.radius[j] + margin_m
        # bounding spheres first: most pairs are far apart
        C = 0.5 * (A2 + B2)
        half = 0.5 * np.linalg.norm(B2 - A2, axis=-1)
        gap = np.linalg.norm(C[:, i] - C[:, j], axis=-1) - half[:, i] - half[:, j]
        rows, cols = np.nonzero(gap < reach)
        if len(rows):
            d = segment_segment_distance(A2[rows, i[cols]], B2[rows, i[cols]], A2[rows, j[cols]], B2[rows, j[cols]])
            touch = d < reach[cols]
            rows, cols = rows[touch], cols[touch]
            if O is not None and len(rows):
                ii, jj = i[cols], j[cols]
                touch = obb_overlap(O[0][rows, ii], O[1][rows, ii], self.obb_h[ii] + margin_m,
                                    O[0][rows, jj], O[1][rows, jj], self.obb_h[jj] + margin_m)
                rows, cols = rows[touch], cols[touch]
        return rows, cols

    def box_contact(self, A: np.ndarray, B: np.ndarray, margin_m: float = 0.0,
                    capsules: np.ndarray | None = None, obb: tuple[np.ndarray, np.ndarray] | None = None) -> np.ndarray:
        """Whether a capsule touches the base box.

        Parameters
        ----------
        A, B : ndarray, shape (N, k, 3)
            End points in the arm frame (possibly turned about joint 1) of the capsules
            ``capsules`` (default: :attr:`box_capsules`, the ones paired with the base).
        margin_m : float
            Extra clearance.
        capsules : ndarray of int, shape (k,), optional
        obb : (C (N, k, 3), R (N, k, 3, 3)), optional
            Their oriented boxes (arm frame); a contact then needs both enclosures to touch.

        Returns
        -------
        hit : ndarray of bool, shape (N,)
        """
        k = self.box_capsules if capsules is None else capsules
        shape = A.shape[:-1]
        flat = None if obb is None else (obb[0].reshape(-1, 3), obb[1].reshape(-1, 3, 3))
        each = self.box_contact_each(A.reshape(-1, 3), B.reshape(-1, 3), np.broadcast_to(self.radius[k], shape).ravel(),
                                     margin_m, obb=flat, half=np.broadcast_to(self.obb_h[k], shape + (3,)).reshape(-1, 3))
        return np.any(each.reshape(shape), axis=-1)

    def in_box_frame(self, P: np.ndarray) -> np.ndarray:
        """Arm-frame points (p, 3) in the base box's frame."""
        return (P - self.arm2box[:3, 3]) @ self.arm2box[:3, :3]

    def box_slab_hits(self, A: np.ndarray, B: np.ndarray, radius: np.ndarray, margin_m: float = 0.0) -> np.ndarray:
        """The first, cheap test of :meth:`box_contact_each` alone (segments against the box grown by
        ``radius + margin_m``): a capsule it clears does not touch the box. (p, 3) x 2, (p,) -> (p,) bool."""
        return segment_hits_expanded_box(self.in_box_frame(A), self.in_box_frame(B), self.box_half, radius + margin_m)

    def box_contact_each(self, A: np.ndarray, B: np.ndarray, radius: np.ndarray, margin_m: float = 0.0,
                         group: np.ndarray | None = None, obb: tuple[np.ndarray, np.ndarray] | None = None,
                         half: np.ndarray | None = None) -> np.ndarray:
        """Per capsule: does segment ``[A, B]`` (arm frame) come within ``radius`` of the box?

        Parameters
        ----------
        A, B : ndarray, shape (p, 3)
        radius : ndarray, shape (p,)
        margin_m : float
        group : ndarray of int, shape (p,), optional
            Capsules of one configuration share a group; once one of them touches for sure,
            the exact (costly) distance of the others is not computed, and they are reported
            as not touching. Only "does any capsule of the group touch" stays exact then.
        obb : (C (p, 3), R (p, 3, 3)), optional
            Oriented boxes of the same parts; with ``half`` (p, 3) their half extents. A contact
            then needs the box to overlap as well.

        Returns
        -------
        touch : ndarray of bool, shape (p,)
        """
        from armstone.robot.distance import point_box_distance

        t = self.arm2box[:3, 3]
        a, b = self.in_box_frame(A), self.in_box_frame(B)
        r = radius + margin_m
        cand = segment_hits_expanded_box(a, b, self.box_half, r)
        touch = np.zeros(cand.shape, dtype=bool)
        if obb is not None and np.any(cand):
            idx = np.flatnonzero(cand)
            ok = obb_overlap(obb[0][idx], obb[1][idx], half[idx] + margin_m,
                             np.broadcast_to(t, (len(idx), 3)), np.broadcast_to(self.arm2box[:3, :3], (len(idx), 3, 3)),
                             np.broadcast_to(self.box_half + margin_m, (len(idx), 3)))
            cand[idx[~ok]] = False
        if not np.any(cand):
            return touch
        # sure contacts first: the axis crosses the box, or an end point is within r of it
        sure = cand & (segment_hits_expanded_box(a, b, self.box_half, np.zeros_like(r))
                       | (point_box_distance(a, self.box_half) < r) | (point_box_distance(b, self.box_half) < r))
        touch |= sure
        rest = cand & ~sure
        if group is not None and np.any(sure):
            rest &= ~np.isin(group, group[sure])
        if np.any(rest):
            touch[rest] = segment_box_distance(a[rest], b[rest], self.box_half) < r[rest]
        return touch

    def root_contact(self, A: np.ndarray, B: np.ndarray, margin_m: float = 0.0,
                     capsules: np.ndarray | None = None, obb: tuple[np.ndarray, np.ndarray] | None = None) -> np.ndarray:
        """Exact (not revolved) contact with the root link's parts.

        Parameters
        ----------
        A, B : ndarray, shape (N, k, 3)
            End points (arm frame) of capsules ``capsules`` (default: all ``m``).
        capsules : ndarray of int, shape (k,), optional
        obb : (C (N, k, 3), R (N, k, 3, 3)), optional
            Their oriented boxes; a contact then needs the boxes to overlap as well.

        Returns
        -------
        hit : ndarray of bool, shape (N,)
        """
        hit = np.zeros(A.shape[0], dtype=bool)
        hit[self.root_touches(A, B, margin_m, capsules, obb)[0]] = True
        return hit

    def root_touches(self, A: np.ndarray, B: np.ndarray, margin_m: float = 0.0, capsules: np.ndarray | None = None,
                     obb: tuple[np.ndarray, np.ndarray] | None = None) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The touches behind :meth:`root_contact`: configuration ``rows`` (h,), position in
        ``capsules`` of the moving capsule ``cols`` (h,), and root capsule ``roots`` (h,)."""
        cap = np.arange(len(self.link)) if capsules is None else np.asarray(capsules)
        pos = {int(c): k for k, c in enumerate(cap)}
        pairs = [(pos[int(i)], int(j)) for i, j in self.root_pairs if int(i) in pos]
        none = np.zeros(0, dtype=int)
        if not pairs:
            return none, none, none
        P = np.array(pairs)
        i, j = P[:, 0], P[:, 1]
        reach = self.radius[cap[i]] + self.root_radius[j] + margin_m
        # bounding spheres first
        ca, ha = 0.5 * (A + B), 0.5 * np.linalg.norm(B - A, axis=-1)
        cr, hr = 0.5 * (self.root_a + self.root_b), 0.5 * np.linalg.norm(self.root_b - self.root_a, axis=-1)
        gap = np.linalg.norm(ca[:, i] - cr[j], axis=-1) - ha[:, i] - hr[j]
        rows, cols = np.nonzero(gap < reach)
        if len(rows):
            d = segment_segment_distance(A[rows, i[cols]], B[rows, i[cols]], self.root_a[j[cols]], self.root_b[j[cols]])
            touch = d < reach[cols]
            rows, cols = rows[touch], cols[touch]
            if obb is not None and len(rows):
                ii, jj = i[cols], j[cols]
                touch = obb_overlap(obb[0][rows, ii], obb[1][rows, ii], self.obb_h[cap[ii]] + margin_m,
                                    self.root_obb_c[jj], self.root_obb_R[jj], self.root_obb_h[jj] + margin_m)
                rows, cols = rows[touch], cols[touch]
        return rows, i[cols], j[cols]

    def contact(self, arm2link: np.ndarray, margin_m: float = 0.0) -> np.ndarray:
        """Self-collision of configurations from their link frames. (..., n+1, 4, 4) -> (...) bool.

        Root-link contacts use its parts as they are, not the revolved capsule.
        """
        A, B = self.endpoints(arm2link)
        C, R = self.boxes(arm2link)
        batch = A.shape[:-2]
        m = len(self.link)
        A2, B2 = A.reshape(-1, m, 3), B.reshape(-1, m, 3)
        C2, R2 = C.reshape(-1, m, 3), R.reshape(-1, m, 3, 3)
        k = self.box_capsules
        hit = self.moving_contact(A2, B2, margin_m, self.moving_pairs[~self.root_pair_mask()], obb=(C2, R2))
        hit |= self.box_contact(A2[:, k], B2[:, k], margin_m, obb=(C2[:, k], R2[:, k]))
        hit |= self.root_contact(A2, B2, margin_m, obb=(C2, R2))
        return hit.reshape(batch)
