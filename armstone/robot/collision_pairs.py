"""Which link pairs to check for self-collision, and whether a mount is physically possible.

Pairs: every pair of links with collision geometry, except adjacent links (joined by a joint,
fixed or not) and pairs whose convex hulls touch in nearly every random configuration (they are
in permanent contact by construction, as MoveIt's setup assistant concludes for its "always in
collision" pairs). The mobile base box is a link like any other, so the arm is checked against it.
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from armstone.errors import InputError
from armstone.robot.urdf import UrdfJoint, UrdfTree, origin_of, resolve_mesh

if TYPE_CHECKING:
    import xml.etree.ElementTree as ET

    from armstone.robot.model import RobotModel


def collision_points(link: ET.Element, urdf_path: Path, package_dirs: list[Path]) -> np.ndarray:
    """Points on the collision geometry of one URDF link, in the link frame. Shape (n, 3).

    The union of :func:`collision_parts`.
    """
    parts = collision_parts(link, urdf_path, package_dirs)
    return np.concatenate(parts) if parts else np.zeros((0, 3))


def collision_parts(link: ET.Element, urdf_path: Path, package_dirs: list[Path]) -> list[np.ndarray]:
    """Points of each ``<collision>`` element of one URDF link, in the link frame.

    Meshes give their vertices (scaled); boxes their corners; cylinders and spheres 32 points on
    rings. A list of arrays of shape (n_k, 3).
    """
    import trimesh

    pts = []
    for col in link.findall("collision"):
        T = origin_of(col, urdf_path, f"link {link.get('name')} collision")
        g = col.find("geometry")
        if g is None or len(g) == 0:
            continue
        shape = g[0]
        if shape.tag == "mesh":
            mesh = trimesh.load(resolve_mesh(shape.get("filename", ""), urdf_path, package_dirs), force="mesh")
            scale = np.array([float(s) for s in shape.get("scale", "1 1 1").split()])
            v = np.asarray(mesh.vertices) * scale
        elif shape.tag == "box":
            half = 0.5 * np.array([float(s) for s in shape.get("size", "0 0 0").split()])
            v = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)]) * half
        elif shape.tag in ("cylinder", "sphere"):
            r = float(shape.get("radius", "0"))
            h = float(shape.get("length", "0")) if shape.tag == "cylinder" else 0.0
            a = np.linspace(0, 2 * np.pi, 16, endpoint=False)
            ring = np.stack([r * np.cos(a), r * np.sin(a), np.zeros_like(a)], axis=-1)
            zs = (-0.5 * h, 0.5 * h) if shape.tag == "cylinder" else (0.0,)
            v = np.concatenate([ring + [0, 0, z] for z in zs])
            if shape.tag == "sphere":
                v = np.concatenate([v, [[0, 0, r], [0, 0, -r]]])
        else:
            continue
        pts.append(v @ T[:3, :3].T + T[:3, 3])
    return pts


def check_mount(
    tree: UrdfTree,
    urdf_path: Path,
    arm_base_link: str,
    chain: list[UrdfJoint],
    package_dirs: list[Path],
    base2arm: np.ndarray,
    base_size_m: np.ndarray,
    tolerance_m: float,
    body_x_m: tuple[float, float] | None = None,
) -> None:
    """Refuse a mount that sinks the arm's root link (or its first moving link) into the base box.

    The first moving link is swept through 24 angles of its joint. A point counts as inside when it
    is deeper than ``tolerance_m`` in the box ``[-L/2, L/2] x [-W/2, W/2] x [0, H]`` (along x
    ``body_x_m`` instead when given: the collision body of a base whose arm stands in a front bay).

    Raises
    ------
    InputError
        Naming the link, the depth and the key to change (``mount.xyz_m``).
    """
    from armstone.robot.rotations import matrix_from_axis_angle

    half = 0.5 * np.asarray(base_size_m, float)
    x0, x1 = (-half[0], half[0]) if body_x_m is None else (float(body_x_m[0]), float(body_x_m[1]))
    lo = np.array([x0, -half[1], 0.0]) + tolerance_m
    hi = np.array([x1, half[1], 2 * half[2]]) - tolerance_m
    checks: list[tuple[str, np.ndarray]] = []
    root_pts = collision_points(tree.links[arm_base_link], urdf_path, package_dirs)
    checks.append((arm_base_link, root_pts @ base2arm[:3, :3].T + base2arm[:3, 3]))
    first = next((j for j in chain if j.type != "fixed"), None)
    if first is not None:
        pts = collision_points(tree.links[first.child], urdf_path, package_dirs)
        pre = np.eye(4)
        for j in chain:
            pre = pre @ j.parent2child
            if j is first:
                break
        lower = max(first.lower, -np.pi) if np.isfinite(first.lower) else -np.pi
        upper = min(first.upper, np.pi) if np.isfinite(first.upper) else np.pi
        for a in np.linspace(lower, upper, 24):
            T = base2arm @ pre
            R = T[:3, :3] @ matrix_from_axis_angle(first.axis, a)
            checks.append((first.child, pts @ R.T + T[:3, 3]))
    for name, p in checks:
        inside = np.all((p > lo) & (p < hi), axis=-1)
        if np.any(inside):
            depth = np.min(np.minimum(p[inside] - lo + tolerance_m, hi + tolerance_m - p[inside]))
            raise InputError(
                f"the mount puts link {name!r} inside the base box (up to {depth * 1000:.0f} mm deep); "
                "move the arm out of the box, e.g. further forward",
                key="mount.xyz_m",
            )


def _hull_geometry(model: RobotModel) -> tuple[Any, Any, list[str]]:
    """pinocchio model and a collision GeometryModel whose meshes are their convex hulls."""
    import coal

    pmodel = model.pinocchio_model()
    geom = model.pinocchio_geometry(pmodel, "collision")
    for g in geom.geometryObjects:
        if isinstance(g.geometry, coal.BVHModelBase):
            g.geometry.buildConvexRepresentation(False)
            g.geometry = g.geometry.convex
    links = [pmodel.frames[g.parentFrame].name for g in geom.geometryObjects]
    return pmodel, geom, links


def _adjacent(urdf_path: Path) -> set[frozenset[str]]:
    from armstone.robot.urdf import parse_urdf

    return {frozenset((j.parent, j.child)) for j in parse_urdf(urdf_path).joints.values()}


def find_collision_pairs(
    model: RobotModel, n_samples: int, always_fraction: float, seed: int
) -> tuple[list[tuple[str, str]], list[tuple[str, str]]]:
    """The link pairs to check, and those of them in contact at ``q_home``.

    Parameters
    ----------
    model : RobotModel
        An assembled model (its ``collision_pairs`` are ignored).
    n_samples : int
        Random configurations (uniform within joint limits) drawn to find pairs always in contact.
    always_fraction : float
        A pair in contact in at least this fraction of the samples is dropped.
    seed : int
        Seed of the sampler.

    Returns
    -------
    pairs : list of (str, str)
        Link pairs, sorted, to check for self-collision.
    at_home : list of (str, str)
        The pairs of ``pairs`` in contact at ``model.q_home``.
    """
    import pinocchio as pin

    pmodel, geom, links = _hull_geometry(model)
    adjacent = _adjacent(model.urdf_path)
    cand: dict[tuple[str, str], list[tuple[int, int]]] = {}
    for a in range(len(links)):
        for b in range(a + 1, len(links)):
            la, lb = links[a], links[b]
            if la == lb or frozenset((la, lb)) in adjacent:
                continue
            cand.setdefault(tuple(sorted((la, lb))), []).append((a, b))
    for ids in cand.values():
        for a, b in ids:
            geom.addCollisionPair(pin.CollisionPair(a, b))
    index = {(cp.first, cp.second): k for k, cp in enumerate(geom.collisionPairs)}
    gdata = geom.createData()
    data = pmodel.createData()
    idx_q = [pmodel.joints[pmodel.getJointId(n)].idx_q for n in model.joint_names]

    def contacts(q_arm: np.ndarray) -> set[tuple[str, str]]:
        q = pin.neutral(pmodel)
        q[idx_q] = q_arm
        pin.computeCollisions(pmodel, data, geom, gdata, q, False)
        return {
            pair for pair, ids in cand.items()
            if any(gdata.collisionResults[index[(a, b)]].isCollision() for a, b in ids)
        }

    rng = np.random.default_rng(seed)
    counts = dict.fromkeys(cand, 0)
    for q_arm in rng.uniform(model.q_lower, model.q_upper, size=(n_samples, model.n_joints)):
        for pair in contacts(q_arm):
            counts[pair] += 1
    pairs = sorted(p for p, c in counts.items() if c < always_fraction * max(n_samples, 1))
    at_home = sorted(contacts(model.q_home) & set(pairs))
    return pairs, at_home

