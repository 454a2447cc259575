"""Reading URDF files: the link tree, the joint chain, mesh references.

Only the standard library's XML parser is used, so reading a URDF is cheap and does not need
pinocchio. Mesh ``filename`` attributes are resolved in this order: ``pybullet_data://rest`` (the
folder of the ``pybullet_data`` package), ``package://pkg/rest`` (``<dir>/pkg/rest`` for each search
directory: the URDF's own folder and its parents, then the extra ``package_dirs``), ``file://``,
absolute paths, and paths relative to the URDF's folder.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from armstone.errors import InputError
from armstone.robot.rotations import transform_from_xyz_rpy

PYBULLET_DATA_PREFIX = "pybullet_data://"


@dataclass
class UrdfJoint:
    """One ``<joint>``: its type, the two links it joins, its origin and its limits."""

    name: str
    type: str
    parent: str
    child: str
    parent2child: np.ndarray  # (4, 4) the <origin> transform at q = 0
    axis: np.ndarray  # (3,) unit axis in the child frame
    lower: float = -np.inf
    upper: float = np.inf
    velocity: float = np.inf
    effort: float = np.inf


@dataclass
class UrdfTree:
    """A parsed URDF: the XML root plus links and joints by name."""

    path: Path
    root: ET.Element
    links: dict[str, ET.Element] = field(default_factory=dict)
    joints: dict[str, UrdfJoint] = field(default_factory=dict)

    def parent_joint(self, link: str) -> UrdfJoint | None:
        for j in self.joints.values():
            if j.child == link:
                return j
        return None

    def chain(self, start_link: str, end_link: str) -> list[UrdfJoint]:
        """Joints from ``start_link`` down to ``end_link`` (fixed ones included), in order.

        Raises
        ------
        InputError
            If either link is missing or ``end_link`` does not descend from ``start_link``.
        """
        for name in (start_link, end_link):
            if name not in self.links:
                raise InputError(
                    f"link {name!r} is not in the URDF; its links are {sorted(self.links)}",
                    file=self.path,
                )
        joints: list[UrdfJoint] = []
        link = end_link
        while link != start_link:
            j = self.parent_joint(link)
            if j is None:
                raise InputError(
                    f"link {end_link!r} does not descend from {start_link!r}", file=self.path
                )
            joints.append(j)
            link = j.parent
        return joints[::-1]

    def subtree_links(self, start_link: str) -> list[str]:
        """``start_link`` and every link below it, parents before children."""
        out = [start_link]
        i = 0
        while i < len(out):
            out.extend(j.child for j in self.joints.values() if j.parent == out[i])
            i += 1
        return out


def _floats(text: str | None, n: int, default: float, where: str, path: Path) -> np.ndarray:
    if text is None:
        return np.full(n, default)
    try:
        vals = np.array([float(v) for v in text.split()])
    except ValueError as exc:
        raise InputError(f"{where}: expected {n} numbers, got {text!r}", file=path) from exc
    if vals.shape != (n,):
        raise InputError(f"{where}: expected {n} numbers, got {text!r}", file=path)
    return vals


def origin_of(elem: ET.Element | None, path: Path, where: str) -> np.ndarray:
    """The ``(4, 4)`` transform of an ``<origin xyz rpy>`` child (identity when absent)."""
    o = None if elem is None else elem.find("origin")
    if o is None:
        return np.eye(4)
    xyz = _floats(o.get("xyz"), 3, 0.0, f"{where} origin xyz", path)
    rpy = _floats(o.get("rpy"), 3, 0.0, f"{where} origin rpy", path)
    return transform_from_xyz_rpy(xyz, rpy)


def resolve_urdf_path(spec: str, *, base_dir: Path | None = None) -> Path:
    """A URDF path from a config: ``pybullet_data://xarm/xarm6_robot.urdf``, absolute or relative.

    Relative paths are taken from ``base_dir`` (the config's folder) when given, else the current
    directory.
    """
    if spec.startswith(PYBULLET_DATA_PREFIX):
        import pybullet_data

        return Path(pybullet_data.getDataPath()) / spec[len(PYBULLET_DATA_PREFIX):]
    if spec.startswith("file://"):
        spec = spec[len("file://"):]
    p = Path(spec).expanduser()
    if not p.is_absolute() and base_dir is not None:
        p = base_dir / p
    return p


def resolve_mesh(filename: str, urdf_path: Path, package_dirs: list[Path]) -> Path:
    """The file a URDF mesh ``filename`` names (see the module docstring for the search order).

    Raises
    ------
    InputError
        If no candidate exists; the message lists the places searched.
    """
    urdf_dir = urdf_path.parent
    if filename.startswith(PYBULLET_DATA_PREFIX):
        candidates = [resolve_urdf_path(filename)]
    elif filename.startswith("package://"):
        rest = filename[len("package://"):]
        dirs = [urdf_dir, *urdf_dir.parents, *package_dirs]
        candidates = [d / rest for d in dirs]
        # pybullet's own convention: drop the package name and look beside the URDF.
        candidates.append(urdf_dir / rest.split("/", 1)[-1])
    elif filename.startswith("file://"):
        candidates = [Path(filename[len("file://"):])]
    else:
        p = Path(filename)
        candidates = [p] if p.is_absolute() else [urdf_dir / p, *(d / p for d in package_dirs)]
    for c in candidates:
        if c.is_file():
            return c.resolve()
    raise InputError(
        f"mesh {filename!r} not found; looked in {[str(c) for c in candidates[:6]]}; "
        "add its folder to arm.package_dirs",
        file=urdf_path,
    )


def parse_urdf(path: Path) -> UrdfTree:
    """Parse a URDF file into links and joints.

    Raises
    ------
    InputError
        If the file is missing, is not XML, is not a ``<robot>``, or a joint is malformed.
    """
    path = Path(path)
    if not path.is_file():
        raise InputError(f"URDF file {str(path)!r} does not exist; fix arm.urdf", file=path)
    try:
        root = ET.parse(path).getroot()
    except ET.ParseError as exc:
        line = exc.position[0] if exc.position else None
        raise InputError(f"the URDF is not valid XML: {exc}", file=path, line=line) from exc
    if root.tag != "robot":
        raise InputError(f"the URDF's root element is <{root.tag}>, expected <robot>", file=path)
    tree = UrdfTree(path=path, root=root)
    for link in root.findall("link"):
        name = link.get("name")
        if not name:
            raise InputError("a <link> has no name", file=path)
        tree.links[name] = link
    for j in root.findall("joint"):
        name = j.get("name") or ""
        jtype = j.get("type") or ""
        parent = j.find("parent")
        child = j.find("child")
        if parent is None or child is None or not name:
            raise InputError(f"joint {name!r} lacks a name, <parent> or <child>", file=path)
        axis = _floats(
            None if j.find("axis") is None else j.find("axis").get("xyz"),
            3, 0.0, f"joint {name} axis", path,
        ) if j.find("axis") is not None else np.array([1.0, 0.0, 0.0])
        norm = np.linalg.norm(axis)
        if jtype in ("revolute", "continuous", "prismatic") and norm == 0:
            raise InputError(f"joint {name!r} has a zero axis", file=path)
        lim = j.find("limit")
        uj = UrdfJoint(
            name=name,
            type=jtype,
            parent=parent.get("link", ""),
            child=child.get("link", ""),
            parent2child=origin_of(j, path, f"joint {name}"),
            axis=axis / norm if norm > 0 else axis,
        )
        if lim is not None:
            uj.lower = float(lim.get("lower", -np.inf if jtype == "continuous" else 0.0))
            uj.upper = float(lim.get("upper", np.inf if jtype == "continuous" else 0.0))
            uj.velocity = float(lim.get("velocity", np.inf))
            uj.effort = float(lim.get("effort", np.inf))
        for end in (uj.parent, uj.child):
            if end not in tree.links:
                raise InputError(f"joint {name!r} names link {end!r}, which is not defined", file=path)
        tree.joints[name] = uj
    if not tree.links:
        raise InputError("the URDF defines no links", file=path)
    return tree
