"""The robot in a layer's log: its URDF, a frame per link at every logged tick, and its visuals.

:func:`robot_for_log` reads the robot's URDF once: the joints in tree order (each ``parent ->
child`` at ``q = 0``, with its axis), and each link's visual (a mesh file's bytes, a box or a
cylinder, with its origin and colour). :func:`link_frames` turns a trace's joint positions into
every joint's ``parent -> child`` transform, so a viewer places each link as the robot had it.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from armstone.robot.rotations import matrix_from_axis_angle, quat_wxyz_from_matrix


@dataclass(frozen=True)
class LinkVisual:
    """One ``<visual>`` of a link: ``kind`` is ``mesh`` (``data`` holds the file), ``box`` or ``cylinder``."""

    link: str
    kind: str
    link2visual: np.ndarray  # (4, 4)
    rgba: tuple[float, float, float, float]
    size: tuple[float, float, float] = (1.0, 1.0, 1.0)  # box size; cylinder (d, d, length); mesh scale
    data: bytes = b""
    media_type: str = ""


@dataclass(frozen=True)
class RobotForLog:
    """The URDF text, its joints in tree order and its visuals.

    Attributes
    ----------
    urdf : str
    root_link : str
    joints : list of (name, type, parent, child, parent2child (4, 4), axis (3,))
    q_index : list of int or None
        For each joint, its column in the trace's ``q`` (None for a fixed joint).
    visuals : list of LinkVisual
    """

    urdf: str
    root_link: str
    joints: list[tuple[str, str, str, str, np.ndarray, np.ndarray]]
    q_index: list[int | None]
    visuals: list[LinkVisual] = field(default_factory=list)


_MEDIA = {".stl": "model/stl", ".glb": "model/gltf-binary", ".dae": "model/vnd.collada+xml", ".obj": "model/obj"}


def robot_for_log(urdf_path: str | Path, joint_names: Sequence[str], package_dirs: Sequence[Path] = ()) -> RobotForLog:
    """Read ``urdf_path`` for the log; ``joint_names`` orders the trace's ``q`` columns."""
    from armstone.robot.urdf import origin_of, parse_urdf, resolve_mesh

    path = Path(urdf_path)
    tree = parse_urdf(path)
    colours: dict[str, tuple[float, ...]] = {}
    for m in tree.root.findall("material"):
        c = m.find("color")
        if m.get("name") and c is not None and c.get("rgba"):
            colours[m.get("name")] = tuple(float(v) for v in c.get("rgba").split())
    children = {j.child for j in tree.joints.values()}
    roots = [name for name in tree.links if name not in children]
    if len(roots) != 1:
        raise ValueError(f"{path}: expected one root link, found {roots}")
    root_link = roots[0]
    order, todo = [], [root_link]
    while todo:  # breadth first from the root: parents before children
        link = todo.pop(0)
        for j in tree.joints.values():
            if j.parent == link:
                order.append(j)
                todo.append(j.child)
    index = {n: i for i, n in enumerate(joint_names)}
    joints = [(j.name, j.type, j.parent, j.child, np.asarray(j.parent2child, float), np.asarray(j.axis, float))
              for j in order]
    q_index = [index.get(j.name) if j.type in ("revolute", "continuous", "prismatic") else None for j in order]
    visuals = []
    for name, elem in tree.links.items():
        for v in elem.findall("visual"):
            geom = v.find("geometry")
            if geom is None:
                continue
            mat = v.find("material")
            rgba = (0.7, 0.7, 0.7, 1.0)
            if mat is not None:
                c = mat.find("color")
                rgba = tuple(float(x) for x in c.get("rgba").split()) if c is not None else colours.get(mat.get("name"), rgba)
            T = origin_of(v, path, f"link {name} visual")
            if geom.find("mesh") is not None:
                mesh = geom.find("mesh")
                file = resolve_mesh(mesh.get("filename"), path, list(package_dirs))
                scale = tuple(float(s) for s in (mesh.get("scale") or "1 1 1").split())
                visuals.append(LinkVisual(name, "mesh", T, rgba, scale, file.read_bytes(),
                                          _MEDIA.get(file.suffix.lower(), "")))
            elif geom.find("box") is not None:
                visuals.append(LinkVisual(name, "box", T, rgba, tuple(float(s) for s in geom.find("box").get("size").split())))
            elif geom.find("cylinder") is not None:
                c = geom.find("cylinder")
                d, L = 2 * float(c.get("radius")), float(c.get("length"))
                visuals.append(LinkVisual(name, "cylinder", T, rgba, (d, d, L)))
    return RobotForLog(path.read_text(), root_link, joints, q_index, visuals)


def link_frames(robot: RobotForLog, q: np.ndarray) -> tuple[list[tuple[str, str]], np.ndarray, np.ndarray]:
    """Every joint's ``parent -> child`` transform at each row of ``q``.

    Parameters
    ----------
    q : ndarray, shape (n, n_joints)

    Returns
    -------
    frames : list of (parent, child), length k
    xyz : ndarray, shape (n, k, 3)
        The child's origin in the parent frame, m.
    quat_wxyz : ndarray, shape (n, k, 4)
    """
    q = np.asarray(q, dtype=np.float64)
    n = len(q)
    frames, xyz, quat = [], [], []
    for (name, jtype, parent, child, P2C, axis), qi in zip(robot.joints, robot.q_index):
        frames.append((parent, child))
        R0, p0 = P2C[:3, :3], P2C[:3, 3]
        if qi is None:
            xyz.append(np.tile(p0, (n, 1)))
            quat.append(np.tile(quat_wxyz_from_matrix(R0), (n, 1)))
        elif jtype == "prismatic":
            xyz.append(p0 + (q[:, qi:qi + 1] * (R0 @ axis)))
            quat.append(np.tile(quat_wxyz_from_matrix(R0), (n, 1)))
        else:
            R = R0 @ matrix_from_axis_angle(np.tile(axis, (n, 1)), q[:, qi])
            xyz.append(np.tile(p0, (n, 1)))
            quat.append(quat_wxyz_from_matrix(R))
    return frames, np.stack(xyz, axis=1), np.stack(quat, axis=1)
