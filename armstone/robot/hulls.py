"""Exact collision checks on the convex parts themselves (coal), behind the capsule proxies.

The capsule proxies (:mod:`armstone.robot.proxies`) never miss a contact of the convex hulls
but report some that are not there: a part that fills its capsule and its oriented box poorly
(the xArm's shoulder end of the upper arm, above the base box, is the main case) is reported
touching where its hull does not. :class:`HullSet` settles every contact the proxies report the
way placo's own ``self_collisions`` does: the URDF's geometry as pinocchio loads it, each mesh
replaced by its convex hull, and coal's narrow phase on each flagged part pair, the pair's two
parts in the order placo checks them (that of ``collisions.json``) and with pinocchio's request
(no contact points). Configurations the proxies clear never reach it, so the proxies stay the
fast prefilter, and the answer is placo's.

(The order matters in rare cases: coal 3.0's GJK without contact points can miss a penetration
of a centimetre for one order of a convex mesh and a box and find it for the other. Following
placo's order keeps the map and the direct IK check on the same side of such cases.)

Part placements come from the numpy kinematics: each part is rigidly attached to one of the
frames of :meth:`ArmKinematics.fk_links`, or to the arm frame (the root link and the base box);
that fixed offset is measured once with pinocchio. coal objects do not pickle: a
:class:`HullSet` holds arrays and the URDF path, and each process loads the geometry once
(:func:`_coal_parts`).
"""

from __future__ import annotations

import functools
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

if TYPE_CHECKING:
    from armstone.robot.kinematics import ArmKinematics
    from armstone.robot.model import RobotModel
    from armstone.robot.proxies import CapsuleSet

ROOT_FRAME = -1  # fixed in the arm frame: the arm's root link
BOX_FRAME = -2  # fixed in the arm frame: the mobile base


@functools.lru_cache(maxsize=4)
def _coal_parts(urdf_path: str) -> tuple[list[str], list[Any], Any, Any]:
    """Geometry objects of the URDF as placo checks them: names, coal geometries, pinocchio models."""
    from pathlib import Path

    import coal
    import pinocchio as pin

    pmodel = pin.buildModelFromUrdf(urdf_path)
    geom = pin.buildGeomFromUrdf(pmodel, urdf_path, pin.GeometryType.COLLISION,
                                 package_dirs=[str(Path(urdf_path).parent)])
    for g in geom.geometryObjects:
        if isinstance(g.geometry, coal.BVHModelBase):
            g.geometry.buildConvexRepresentation(False)
            g.geometry = g.geometry.convex
    return [g.name for g in geom.geometryObjects], [g.geometry for g in geom.geometryObjects], pmodel, geom


@dataclass
class HullSet:
    """The convex parts of a robot's links, indexed to match a :class:`CapsuleSet`.

    Attributes
    ----------
    urdf_path : str
    names : list of str, length P
        pinocchio geometry object of each part.
    frame : ndarray of int, shape (P,)
        Frame of :meth:`ArmKinematics.fk_links` carrying the part, or :data:`ROOT_FRAME` /
        :data:`BOX_FRAME` (fixed in the arm frame).
    frame2part : ndarray, shape (P, 4, 4)
        The part's placement in that frame (in the arm frame for the fixed ones).
    capsule_part : ndarray of int, shape (m,)
        Part enclosed by each capsule of the :class:`CapsuleSet` (``-1``: the revolved root capsule).
    root_capsule_part : ndarray of int, shape (r,)
        Part enclosed by each of the root link's own capsules (``CapsuleSet.root_a``).
    box_part : int
        The base box.
    first : ndarray of bool, shape (P, P)
        ``first[a, b]``: placo checks the pair with part ``a`` first (its link comes first in
        the model's collision pair).
    """

    urdf_path: str
    names: list[str]
    frame: np.ndarray
    frame2part: np.ndarray
    capsule_part: np.ndarray
    root_capsule_part: np.ndarray
    box_part: int
    first: np.ndarray

    @classmethod
    def from_model(cls, model: RobotModel, kin: ArmKinematics, caps: CapsuleSet) -> HullSet:
        """Match the URDF's geometry objects to the capsules and measure the part offsets.

        Raises
        ------
        ValueError
            If a link has a different number of parts than the proxies were fitted to, or the
            base link is not one box.
        """
        import pinocchio as pin

        names, _, pmodel, geom = _coal_parts(str(model.urdf_path))
        link_of = [pmodel.frames[g.parentFrame].name for g in geom.geometryObjects]
        frames = {name: i for i, name in enumerate(kin.link_names)}
        frames[model.nozzle_link] = kin.n
        frames[model.arm_base_link] = ROOT_FRAME
        frames[model.base_link] = BOX_FRAME
        data, gdata = pmodel.createData(), geom.createData()
        q = np.zeros(pmodel.nq)
        q_arm = 0.5 * (np.clip(model.q_lower, -3.0, 3.0) + np.clip(model.q_upper, -3.0, 3.0))
        for name, v in zip(model.joint_names, q_arm):
            q[pmodel.joints[pmodel.getJointId(name)].idx_q] = v
        pin.updateGeometryPlacements(pmodel, data, geom, gdata, q)
        base2link = model.base2arm @ kin.fk_links(q_arm)
        arm2base = np.linalg.inv(model.base2arm)
        frame, frame2part, by_link = [], [], {}
        for k, (g, link) in enumerate(zip(geom.geometryObjects, link_of)):
            f = frames.get(link)
            if f is None:
                raise ValueError(f"collision geometry {g.name!r} is on link {link!r}, which the arm model does not know")
            oMg = gdata.oMg[k].homogeneous
            frame.append(f)
            frame2part.append(arm2base @ oMg if f < 0 else np.linalg.inv(base2link[f]) @ oMg)
            by_link.setdefault(link, []).append(k)

        def part_index(link: str, k: int) -> int:
            ids = by_link.get(link, [])
            if not 0 <= k < len(ids):
                raise ValueError(f"link {link!r}: the proxies have part {k}, the URDF geometry {len(ids)} parts")
            return ids[k]

        cap_part = np.array([-1 if k < 0 else part_index(link, int(k)) for link, k in zip(caps.link, caps.part)], dtype=int)
        root_part = np.array([part_index(model.arm_base_link, int(k)) for k in caps.root_part], dtype=int)
        box = by_link.get(model.base_link, [])
        if len(box) != 1:
            raise ValueError(f"the base link {model.base_link!r} needs exactly one collision box, has {len(box)}")
        n_parts = len(names)
        first = np.tri(n_parts, dtype=bool).T  # pairs outside the model's list: lower index first
        for la, lb in model.collision_pairs:
            for a in by_link.get(la, []):
                for b in by_link.get(lb, []):
                    first[a, b], first[b, a] = True, False
        return cls(urdf_path=str(model.urdf_path), names=names, frame=np.array(frame, dtype=int),
                   frame2part=np.array(frame2part), capsule_part=cap_part, root_capsule_part=root_part,
                   box_part=int(box[0]), first=first)

    # ------------------------------------------------------------------ placements
    def placements(self, parts: np.ndarray, arm2link: np.ndarray, turn: np.ndarray | None = None) -> np.ndarray:
        """Arm-frame poses of parts of configurations.

        Parameters
        ----------
        parts : ndarray of int, shape (k,)
        arm2link : ndarray, shape (k, n + 1, 3 or 4, 4)
            Link frames of each item's configuration (:meth:`ArmKinematics.fk_links`; the last
            row may be left out). Ignored for parts fixed in the arm frame.
        turn : ndarray, shape (k,), optional
            Azimuth by which each item is turned about joint 1's axis (the arm frame's z), rad;
            parts fixed in the arm frame do not turn.

        Returns
        -------
        arm2part : ndarray, shape (k, 4, 4)
        """
        parts = np.asarray(parts, dtype=int)
        k = len(parts)
        f = self.frame[parts]
        out = np.broadcast_to(np.eye(4), (k, 4, 4)).copy()
        moving = f >= 0
        if np.any(moving):
            idx = np.flatnonzero(moving)
            L = np.asarray(arm2link[idx, f[idx]], dtype=np.float64)[:, :3, :]
            R, p = L[:, :, :3], L[:, :, 3]
            P = self.frame2part[parts[idx]]
            Rp = R @ P[:, :3, :3]
            pp = np.einsum("kij,kj->ki", R, P[:, :3, 3]) + p
            if turn is not None:
                c, s = np.cos(turn[idx]), np.sin(turn[idx])
                Rz = np.zeros((len(idx), 3, 3))
                Rz[:, 0, 0], Rz[:, 0, 1], Rz[:, 1, 0], Rz[:, 1, 1], Rz[:, 2, 2] = c, -s, s, c, 1.0
                Rp = Rz @ Rp
                pp = np.einsum("kij,kj->ki", Rz, pp)
            out[idx, :3, :3], out[idx, :3, 3] = Rp, pp
        if not np.all(moving):
            idx = np.flatnonzero(~moving)
            out[idx] = self.frame2part[parts[idx]]
        return out

    # ------------------------------------------------------------------ exact tests
    def collide(self, part_a: np.ndarray, arm2a: np.ndarray, part_b: np.ndarray, arm2b: np.ndarray,
                margin_m: float = 0.0, group: np.ndarray | None = None) -> tuple[np.ndarray, int]:
        """Do the convex parts touch? coal's narrow phase, as placo's check asks it.

        Parameters
        ----------
        part_a, part_b : ndarray of int, shape (k,)
        arm2a : ndarray, shape (k, 4, 4)
            Their poses (:meth:`placements`).
        arm2b : ndarray, shape (k, 4, 4) or (4, 4)
            Likewise; one (4, 4) pose is that of every ``part_b`` (set in coal once).
        margin_m : float
            coal's security margin: parts closer than this count as touching (placo: 0).
        group : ndarray of int, shape (k,), optional
            Items of one group (one configuration) stop being tested once one of them touches;
            the rest are then reported as not touching: only "does any item of the group touch"
            is answered.

        Returns
        -------
        touch : ndarray of bool, shape (k,)
        n_queries : int
            coal queries made.
        """
        import coal

        _, geoms, _, _ = _coal_parts(self.urdf_path)
        req = coal.CollisionRequest()
        req.enable_contact = False
        req.num_max_contacts = 1
        req.security_margin = float(margin_m)
        res = coal.CollisionResult()
        part_a, part_b = np.asarray(part_a, dtype=int), np.asarray(part_b, dtype=int)
        swap = (~self.first[part_a, part_b]).tolist()
        ia, ib = part_a.tolist(), part_b.tolist()
        # rows split up front (a list's rows reach coal faster than an array's, ~0.7 us a query)
        Ra, pa = list(np.ascontiguousarray(arm2a[:, :3, :3])), list(np.ascontiguousarray(arm2a[:, :3, 3]))
        tf_a, tf_b = coal.Transform3s(), coal.Transform3s()
        fixed_b = np.ndim(arm2b) == 2
        if fixed_b:
            tf_b.setRotation(np.ascontiguousarray(arm2b[:3, :3]))
            tf_b.setTranslation(np.ascontiguousarray(arm2b[:3, 3]))
        else:
            Rb, pb = list(np.ascontiguousarray(arm2b[:, :3, :3])), list(np.ascontiguousarray(arm2b[:, :3, 3]))
        out = np.zeros(len(part_a), dtype=bool)
        done: set[int] = set()
        gs = group.tolist() if group is not None else None
        n = 0
        collide = coal.collide
        for e in range(len(ia)):
            if gs is not None and gs[e] in done:
                continue
            tf_a.setRotation(Ra[e])
            tf_a.setTranslation(pa[e])
            if not fixed_b:
                tf_b.setRotation(Rb[e])
                tf_b.setTranslation(pb[e])
            res.clear()
            n += 1
            # the pair in placo's order (HullSet.first)
            hit = (collide(geoms[ib[e]], tf_b, geoms[ia[e]], tf_a, req, res) if swap[e] else
                   collide(geoms[ia[e]], tf_a, geoms[ib[e]], tf_b, req, res))
            if hit:
                out[e] = True
                if gs is not None:
                    done.add(gs[e])
        return out, n

    def box_contact(self, parts: np.ndarray, arm2part: np.ndarray, margin_m: float = 0.0,
                    group: np.ndarray | None = None) -> tuple[np.ndarray, int]:
        """:meth:`collide` of moving parts (poses ``arm2part`` (k, 4, 4)) with the base box."""
        return self.collide(parts, arm2part, np.full(len(parts), self.box_part), self.frame2part[self.box_part],
                            margin_m, group)

    def box_contact_any(self, parts: np.ndarray, arm2link: np.ndarray, turn: np.ndarray | None, group: np.ndarray,
                        margin_m: float = 0.0) -> tuple[np.ndarray, int]:
        """``box_contact(parts, placements(parts, arm2link, turn), margin_m, group)``, the same answers
        from the same coal queries, with the parts placed only when they are queried.

        The groups' items are taken in rounds -- every group's first item, then the second item
        of the groups none of whose items touched so far, ... -- so each group's items are still
        tried in their order until one touches, and the items never tried (most: a part the
        proxies flag against the box usually touches it) are never placed.

        Returns
        -------
        touch : ndarray of bool, shape (k,)
        n_queries : int
        """
        parts, group = np.asarray(parts, dtype=int), np.asarray(group)
        k = len(parts)
        out = np.zeros(k, dtype=bool)
        if k == 0:
            return out, 0
        order = np.argsort(group, kind="stable")
        g = group[order]
        start = np.flatnonzero(np.r_[True, g[1:] != g[:-1]])
        end = np.r_[start[1:], k]
        pos = start.copy()
        open_ = np.ones(len(start), dtype=bool)
        n = 0
        while True:
            act = np.flatnonzero(open_ & (pos < end))
            if len(act) == 0:
                break
            e = order[pos[act]]
            touch, m = self.box_contact(parts[e], self.placements(parts[e], arm2link[e],
                                                                   None if turn is None else turn[e]), margin_m)
            n += m
            out[e[touch]] = True
            open_[act[touch]] = False
            pos[act] += 1
        return out, n

    # ------------------------------------------------------------------ settling proxy flags
    def settle_moving(self, caps: CapsuleSet, arm2link: np.ndarray, A: np.ndarray, B: np.ndarray,
                      obb: tuple[np.ndarray, np.ndarray], flagged: np.ndarray, margin_m: float = 0.0,
                      pairs: np.ndarray | None = None) -> tuple[np.ndarray, int]:
        """Exact contact among the arm's own parts, for the configurations the proxies flag.

        Parameters
        ----------
        caps : CapsuleSet
        arm2link : ndarray, shape (N, n + 1, 4, 4)
        A, B : ndarray, shape (N, m, 3)
            Capsule end points (:meth:`CapsuleSet.endpoints`).
        obb : (ndarray (N, m, 3), ndarray (N, m, 3, 3))
            Their oriented boxes (:meth:`CapsuleSet.boxes`).
        flagged : ndarray of bool, shape (N,)
            :meth:`CapsuleSet.moving_contact` of the same configurations and ``pairs``.
        margin_m : float
        pairs : ndarray of int, shape (p, 2), optional
            Capsule pairs (default :attr:`CapsuleSet.moving_pairs`); none may be the revolved
            root capsule (:meth:`settle_root` settles the root link's parts).

        Returns
        -------
        contact : ndarray of bool, shape (N,)
            ``flagged`` with the proxies' false contacts cleared.
        n_queries : int
            coal queries made.
        """
        out = np.array(flagged, dtype=bool)
        idx = np.flatnonzero(out)
        if len(idx) == 0:
            return out, 0
        pairs = caps.moving_pairs if pairs is None else pairs
        rows, cols = caps.moving_touches(A[idx], B[idx], margin_m, pairs, (obb[0][idx], obb[1][idx]))
        pa, pb = self.capsule_part[pairs[cols, 0]], self.capsule_part[pairs[cols, 1]]
        if np.any(pa < 0) or np.any(pb < 0):
            raise ValueError("settle_moving cannot settle pairs with the revolved root capsule")
        key = unique_rows(rows, np.minimum(pa, pb), np.maximum(pa, pb))
        L = arm2link[idx[key[:, 0]]]
        touch, n = self.collide(key[:, 1], self.placements(key[:, 1], L), key[:, 2], self.placements(key[:, 2], L),
                                margin_m, group=key[:, 0])
        out[idx] = False
        out[idx[key[touch, 0]]] = True
        return out, n


def unique_rows(*cols: np.ndarray) -> np.ndarray:
    """Distinct rows of non-negative integer columns, sorted. -> (u, len(cols)) int."""
    cols = [np.asarray(c, dtype=np.int64) for c in cols]
    if len(cols[0]) == 0:
        return np.zeros((0, len(cols)), dtype=np.int64)
    size = [int(c.max()) + 1 for c in cols]
    key = np.ravel_multi_index(cols, size)
    return np.stack(np.unravel_index(np.unique(key), size), axis=1)


def exact_contact(caps: CapsuleSet, hulls: HullSet, arm2link: np.ndarray, margin_m: float = 0.0) -> np.ndarray:
    """Self-collision of configurations as placo's check finds it: proxies first, coal on their flags.

    The exact counterpart of :meth:`CapsuleSet.contact`: the arm's own parts, the root link's
    parts (not the revolved capsule) and the base box.

    Parameters
    ----------
    caps : CapsuleSet
    hulls : HullSet
        Built for ``caps``.
    arm2link : ndarray, shape (N, n + 1, 4, 4)
        :meth:`ArmKinematics.fk_links` of the configurations.
    margin_m : float

    Returns
    -------
    hit : ndarray of bool, shape (N,)
    """
    A, B = caps.endpoints(arm2link)
    obb = caps.boxes(arm2link)
    own = caps.moving_pairs[~caps.root_pair_mask()]
    hit, _ = hulls.settle_moving(caps, arm2link, A, B, obb, caps.moving_contact(A, B, margin_m, own, obb=obb),
                                 margin_m, own)
    N, k = len(A), caps.box_capsules
    touch = caps.box_contact_each(A[:, k].reshape(-1, 3), B[:, k].reshape(-1, 3), np.tile(caps.radius[k], N), margin_m,
                                  obb=(obb[0][:, k].reshape(-1, 3), obb[1][:, k].reshape(-1, 3, 3)),
                                  half=np.tile(caps.obb_h[k], (N, 1)))
    rows, cols = np.divmod(np.flatnonzero(touch), len(k))
    key = unique_rows(rows, hulls.capsule_part[k[cols]])
    got, _ = hulls.box_contact(key[:, 1], hulls.placements(key[:, 1], arm2link[key[:, 0]]), margin_m, group=key[:, 0])
    hit[key[got, 0]] = True
    rows, cols, roots = caps.root_touches(A, B, margin_m, obb=obb)
    key = unique_rows(rows, hulls.capsule_part[cols], hulls.root_capsule_part[roots])
    got, _ = hulls.collide(key[:, 1], hulls.placements(key[:, 1], arm2link[key[:, 0]]), key[:, 2],
                           hulls.placements(key[:, 2], arm2link[key[:, 0]]), margin_m, group=key[:, 0])
    hit[key[got, 0]] = True
    return hit
