"""Assemble the mobile manipulator's URDF from a robot description.

The description is a plain mapping (the ``robot`` stage passes its validated config); its keys:

``name``
    Robot name.
``arm``
    ``urdf`` (``pybullet_data://...``, absolute, or relative to ``config_dir``), ``package_dirs``
    (extra folders for ``package://`` meshes), ``base_link`` (the arm's root link, attached to the
    mobile base), ``flange_link``, optional ``q_lower`` / ``q_upper`` / ``qd_max`` overrides
    (rad, rad/s; default: the URDF's limits), ``q_home`` (rad).
``base``
    ``link`` (name of the base link), ``size_m`` ``[length, width, height]``, ``mass_kg``,
    ``v_max_mps`` ``[vx, vy]``, ``omega_max_radps``, optional ``body_x_m`` ``[x_min, x_max]`` (the
    collision body's extent along x when the arm stands in a bay in front of it; default: the
    whole length).
``mount``
    ``xyz_m``, ``rpy_rad``: pose of the arm's root link in the base frame (``base2arm``).
``tool``
    ``link``, ``xyz_m``, ``rpy_rad`` (``flange2nozzle``), ``nozzle_diameter_m``, ``body_radius_m``
    (the collision cylinder of the extruder, from the flange to the tip), ``mass_kg``.
``collision``
    ``split_convex_parts`` (check each object of a multi-object OBJ collision mesh -- a V-HACD
    decomposition -- as its own convex part), ``samples`` (random configurations used to find
    pairs always in contact), ``always_fraction``
    (a pair in contact in at least this fraction of them is left out, as MoveIt's setup assistant
    does), ``mount_tolerance_m`` (how deep the arm's root link may sink into the base box), ``seed``.

The output folder gets ``robot.urdf`` (root link = the base box; the arm's links below a fixed
joint ``base2arm``; a fixed ``nozzle`` link on the flange), ``meshes/`` (every mesh the URDF uses,
copied, referenced by relative paths), ``collisions.json`` (placo reads it by itself) and
``robot.json``. placo, pinocchio (``package_dirs=[folder]``) and pybullet all load it.
"""

from __future__ import annotations

import copy
import json
import re
import shutil
import xml.etree.ElementTree as ET
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

from armstone.errors import InputError
from armstone.robot.model import RobotModel
from armstone.robot.rotations import transform_from_xyz_rpy
from armstone.robot.urdf import UrdfTree, parse_urdf, resolve_mesh, resolve_urdf_path

_MTLLIB = re.compile(rb"^\s*mtllib\s+(\S+)", re.MULTILINE)


def _fmt(v: np.ndarray | list[float]) -> str:
    return " ".join(f"{float(x):.12g}" for x in v)


def _box_inertia(mass: float, size: np.ndarray) -> tuple[float, float, float]:
    lx, ly, lz = size
    return (mass * (ly**2 + lz**2) / 12, mass * (lx**2 + lz**2) / 12, mass * (lx**2 + ly**2) / 12)


def _add_inertial(link: ET.Element, mass: float, com: list[float], diag: tuple[float, float, float]) -> None:
    inertial = ET.SubElement(link, "inertial")
    ET.SubElement(inertial, "origin", xyz=_fmt(com), rpy="0 0 0")
    ET.SubElement(inertial, "mass", value=f"{mass:.12g}")
    ET.SubElement(
        inertial, "inertia", ixx=f"{diag[0]:.12g}", ixy="0", ixz="0", iyy=f"{diag[1]:.12g}", iyz="0",
        izz=f"{diag[2]:.12g}",
    )


def _add_shape(link: ET.Element, tag: str, xyz: list[float], geometry: ET.Element, material: str | None) -> None:
    el = ET.SubElement(link, tag)
    ET.SubElement(el, "origin", xyz=_fmt(xyz), rpy="0 0 0")
    g = ET.SubElement(el, "geometry")
    g.append(copy.deepcopy(geometry))
    if material is not None and tag == "visual":
        ET.SubElement(el, "material", name=material)


def _mesh_dest(filename: str, src: Path, used: dict[str, Path]) -> str:
    """A relative path under ``meshes/`` for a mesh, keeping the source's folder structure."""
    for prefix in ("package://", "pybullet_data://", "file://"):
        if filename.startswith(prefix):
            rel = filename[len(prefix):]
            break
    else:
        rel = filename if not Path(filename).is_absolute() else src.name
    rel = "/".join(part for part in Path(rel).parts if part not in ("..", "/", "."))
    dest = f"meshes/{rel}"
    stem, n = dest, 1
    while dest in used and used[dest] != src:
        dest = f"{Path(stem).with_suffix('')}_{n}{Path(stem).suffix}"
        n += 1
    used[dest] = src
    return dest


def split_obj_parts(src: Path) -> list[str]:
    """The objects (``o`` sections) of an OBJ file as separate OBJ texts, vertices renumbered.

    A V-HACD collision mesh is a set of convex parts stored as objects of one file; kept as one
    mesh, placo and pinocchio check the convex hull of their union, which is much fatter.
    Returns one text per object (a single-object file gives one text, unchanged in content).
    """
    verts: list[str] = []
    parts: list[list[list[int]]] = []
    for line in src.read_text(errors="replace").splitlines():
        if line.startswith("v "):
            verts.append(line)
        elif line.startswith("o ") or (line.startswith("f ") and not parts):
            parts.append([])
        if line.startswith("f "):
            parts[-1].append([int(tok.split("/")[0]) for tok in line.split()[1:]])
    texts = []
    for faces in parts:
        if not faces:
            continue
        used = sorted({(i - 1 if i > 0 else len(verts) + i) for f in faces for i in f})
        index = {v: k + 1 for k, v in enumerate(used)}
        body = [verts[v] for v in used]
        body += ["f " + " ".join(str(index[i - 1 if i > 0 else len(verts) + i]) for i in f) for f in faces]
        texts.append("\n".join(body) + "\n")
    return texts


def _split_collisions(link: ET.Element, out_dir: Path) -> None:
    """Replace each multi-object OBJ collision of ``link`` by one collision per object."""
    for col in list(link.findall("collision")):
        mesh = col.find("geometry/mesh")
        if mesh is None or not mesh.get("filename", "").lower().endswith(".obj"):
            continue
        src = out_dir / mesh.get("filename")
        texts = split_obj_parts(src)
        if len(texts) < 2:
            continue
        at = list(link).index(col)
        link.remove(col)
        for k, text in enumerate(texts):
            name = src.with_name(f"{src.stem}_part{k}.obj")
            name.write_text(text)
            part = copy.deepcopy(col)
            part.find("geometry/mesh").set("filename", str(name.relative_to(out_dir)))
            link.insert(at + k, part)


def _copy_meshes(links: list[ET.Element], tree: UrdfTree, package_dirs: list[Path], out_dir: Path) -> None:
    used: dict[str, Path] = {}
    for link in links:
        for mesh in link.iter("mesh"):
            filename = mesh.get("filename", "")
            src = resolve_mesh(filename, tree.path, package_dirs)
            dest = _mesh_dest(filename, src, used)
            target = out_dir / dest
            target.parent.mkdir(parents=True, exist_ok=True)
            shutil.copyfile(src, target)
            if src.suffix.lower() == ".obj":  # material libraries beside OBJ files
                for lib in _MTLLIB.findall(src.read_bytes()):
                    mtl = src.parent / lib.decode(errors="replace")
                    if mtl.is_file():
                        shutil.copyfile(mtl, target.parent / mtl.name)
            mesh.set("filename", dest)


def _limits(tree: UrdfTree, joints: list[str], arm: Mapping[str, Any]) -> tuple[np.ndarray, ...]:
    lo = np.array([tree.joints[j].lower for j in joints])
    hi = np.array([tree.joints[j].upper for j in joints])
    qd = np.array([tree.joints[j].velocity for j in joints])
    for key, default in (("q_lower", lo), ("q_upper", hi), ("qd_max", qd)):
        val = arm.get(key)
        if val is None:
            continue
        arr = np.asarray(val, float)
        if arr.shape != default.shape:
            raise InputError(f"needs {len(joints)} values (one per joint {joints}), got {len(arr)}", key=f"arm.{key}")
        default[:] = arr
    if np.any(lo >= hi):
        raise InputError(f"every lower limit must be below its upper limit: {lo} vs {hi}", key="arm.q_lower")
    if not np.all(np.isfinite(lo)) or not np.all(np.isfinite(hi)):
        raise InputError("joint limits must be finite; give arm.q_lower and arm.q_upper", key="arm.q_lower")
    if not np.all(np.isfinite(qd)) or np.any(qd <= 0):
        raise InputError(f"joint speed limits must be positive and finite, got {qd}", key="arm.qd_max")
    return lo, hi, qd


def _add_base(robot: ET.Element, base: Mapping[str, Any], base_link: str, size: np.ndarray,
              body_x: tuple[float, float] | None) -> float:
    """The base link: a box of ``size`` (its body spanning ``body_x`` along x, if given); its mass."""
    base_el = ET.SubElement(robot, "link", name=base_link)
    mass = float(base["mass_kg"])
    if mass <= 0:
        raise InputError("the base needs a positive mass (pybullet's floating root needs one)", key="base.mass_kg")
    body = size.copy()
    centre = [0.0, 0.0, 0.5 * size[2]]
    if body_x is not None:
        body[0] = body_x[1] - body_x[0]
        centre[0] = 0.5 * (body_x[0] + body_x[1])
    _add_inertial(base_el, mass, centre, _box_inertia(mass, body))
    box = ET.Element("box", size=_fmt(body))
    _add_shape(base_el, "visual", centre, box, "armstone_base")
    _add_shape(base_el, "collision", centre, box, None)
    return mass


def _add_arm(robot: ET.Element, tree: UrdfTree, arm_base: str, base_link: str, joint_names: list[str],
             limits: tuple[np.ndarray, np.ndarray, np.ndarray], mount: Mapping[str, Any], package_dirs: list[Path],
             out_dir: Path, split_convex_parts: bool) -> None:
    """The arm's links from ``arm_base`` on (meshes copied into ``out_dir``, collisions split into
    convex parts), its fixed mount on the base and its joints with the configured limits."""
    lo, hi, qd = limits
    keep = tree.subtree_links(arm_base)
    arm_links = [copy.deepcopy(tree.links[name]) for name in keep]
    _copy_meshes(arm_links, tree, package_dirs, out_dir)
    if split_convex_parts:
        for link in arm_links:
            _split_collisions(link, out_dir)
        referenced = {m.get("filename") for link in arm_links for m in link.iter("mesh")}
        for f in (out_dir / "meshes").rglob("*.obj"):
            if str(f.relative_to(out_dir)) not in referenced:
                f.unlink()
    j = ET.SubElement(robot, "joint", name="base2arm", type="fixed")
    ET.SubElement(j, "parent", link=base_link)
    ET.SubElement(j, "child", link=arm_base)
    ET.SubElement(j, "origin", xyz=_fmt(mount["xyz_m"]), rpy=_fmt(mount["rpy_rad"]))
    robot.extend(arm_links)
    for joint in tree.root.findall("joint"):
        if joint.find("child").get("link") in keep[1:]:
            jel = copy.deepcopy(joint)
            if jel.get("name") in joint_names:
                i = joint_names.index(jel.get("name"))
                lim = jel.find("limit")
                if lim is None:
                    lim = ET.SubElement(jel, "limit", effort="0")
                lim.set("lower", f"{lo[i]:.12g}")
                lim.set("upper", f"{hi[i]:.12g}")
                lim.set("velocity", f"{qd[i]:.12g}")
            robot.append(jel)


def _add_tool(robot: ET.Element, tool: Mapping[str, Any], flange: str, tool_link: str,
              flange2nozzle: np.ndarray) -> None:
    """The tool link, a cylinder from the flange to the tip along the nozzle frame's -z, fixed on the flange."""
    L = float(np.linalg.norm(flange2nozzle[:3, 3]))
    tool_el = ET.SubElement(robot, "link", name=tool_link)
    r = float(tool["body_radius_m"])
    _add_inertial(tool_el, float(tool["mass_kg"]), [0.0, 0.0, -0.5 * L],
                  (float(tool["mass_kg"]) * (3 * r**2 + L**2) / 12,) * 2 + (float(tool["mass_kg"]) * r**2 / 2,))
    cyl = ET.Element("cylinder", radius=f"{r:.12g}", length=f"{L:.12g}")
    _add_shape(tool_el, "visual", [0.0, 0.0, -0.5 * L], cyl, "armstone_tool")
    _add_shape(tool_el, "collision", [0.0, 0.0, -0.5 * L], cyl, None)
    j = ET.SubElement(robot, "joint", name="flange2nozzle", type="fixed")
    ET.SubElement(j, "parent", link=flange)
    ET.SubElement(j, "child", link=tool_link)
    ET.SubElement(j, "origin", xyz=_fmt(tool["xyz_m"]), rpy=_fmt(tool["rpy_rad"]))


def assemble_robot(spec: Mapping[str, Any], out_dir: str | Path, *, config_dir: Path | None = None) -> RobotModel:
    """Build ``robot.urdf``, ``meshes/``, ``collisions.json`` and ``robot.json`` in ``out_dir``.

    Every check on the description runs before anything is written: the arm URDF parses, the named
    links exist and form a chain, limits are sane, the mount keeps the arm's root link outside the
    base box, and ``q_home`` is within limits.

    Parameters
    ----------
    spec : mapping
        The robot description (keys in the module docstring).
    out_dir : str or Path
        Output folder (created).
    config_dir : Path, optional
        Folder relative ``arm.urdf`` paths are taken from.

    Returns
    -------
    RobotModel
        The saved model (its ``urdf_path`` points into ``out_dir``).

    Raises
    ------
    InputError
        On any of the problems above, naming the config key to change.
    """
    from armstone.robot.collision_pairs import check_mount, find_collision_pairs

    arm, base, mount, tool = spec["arm"], spec["base"], spec["mount"], spec["tool"]
    coll = spec.get("collision", {})
    out_dir = Path(out_dir)

    src_path = resolve_urdf_path(str(arm["urdf"]), base_dir=config_dir)
    tree = parse_urdf(src_path)
    arm_base, flange = arm["base_link"], arm["flange_link"]
    for key, link in (("arm.base_link", arm_base), ("arm.flange_link", flange)):
        if link not in tree.links:
            raise InputError(
                f"link {link!r} is not in {src_path.name}; its links are {sorted(tree.links)}", key=key
            )
    chain = tree.chain(arm_base, flange)
    joint_names = [j.name for j in chain if j.type != "fixed"]
    base_link, tool_link = base["link"], tool["link"]
    for key, link in (("base.link", base_link), ("tool.link", tool_link)):
        if link in tree.links:
            raise InputError(f"link name {link!r} is already used by the arm URDF; choose another", key=key)
    lo, hi, qd = _limits(tree, joint_names, arm)
    q_home = np.asarray(arm.get("q_home", np.zeros(len(joint_names))), float)
    if q_home.shape != lo.shape or np.any(q_home < lo) or np.any(q_home > hi):
        raise InputError(f"q_home must be {len(joint_names)} angles within the joint limits, got {q_home}", key="arm.q_home")
    size = np.asarray(base["size_m"], float)
    if size.shape != (3,) or np.any(size <= 0):
        raise InputError(f"base.size_m must be three positive lengths, got {base['size_m']}", key="base.size_m")
    base2arm = transform_from_xyz_rpy(np.asarray(mount["xyz_m"], float), np.asarray(mount["rpy_rad"], float))
    flange2nozzle = transform_from_xyz_rpy(np.asarray(tool["xyz_m"], float), np.asarray(tool["rpy_rad"], float))
    package_dirs = [resolve_urdf_path(str(d), base_dir=config_dir) for d in arm.get("package_dirs", [])]
    for link in tree.subtree_links(arm_base):
        for mesh in tree.links[link].iter("mesh"):
            resolve_mesh(mesh.get("filename", ""), src_path, package_dirs)  # fail before writing
    body_x = base.get("body_x_m")
    if body_x is not None:
        body_x = (float(body_x[0]), float(body_x[1]))
        if not -0.5 * size[0] <= body_x[0] < body_x[1] <= 0.5 * size[0]:
            raise InputError(f"base.body_x_m must be [x_min, x_max] with -{0.5 * size[0]:g} <= x_min < x_max <= "
                             f"{0.5 * size[0]:g} (within base.size_m's length), got {list(body_x)}", key="base.body_x_m")
    check_mount(tree, src_path, arm_base, chain, package_dirs, base2arm, size,
                float(coll.get("mount_tolerance_m", 0.005)), body_x)

    # ---------------------------------------------------------------- the new tree
    robot = ET.Element("robot", name=str(spec.get("name", "robot")))
    for mat in tree.root.findall("material"):
        robot.append(copy.deepcopy(mat))
    ET.SubElement(robot, "material", name="armstone_base").append(ET.Element("color", rgba="0.3 0.3 0.32 1"))
    ET.SubElement(robot, "material", name="armstone_tool").append(ET.Element("color", rgba="0.85 0.55 0.1 1"))
    mass = _add_base(robot, base, base_link, size, body_x)
    _add_arm(robot, tree, arm_base, base_link, joint_names, (lo, hi, qd), mount, package_dirs, out_dir,
             bool(coll.get("split_convex_parts", True)))
    _add_tool(robot, tool, flange, tool_link, flange2nozzle)

    ET.indent(robot)
    urdf_path = out_dir / "robot.urdf"
    urdf_path.write_text('<?xml version="1.0"?>\n<!-- assembled by armstone.robot.assemble -->\n'
                         + ET.tostring(robot, encoding="unicode") + "\n")

    model = RobotModel(
        urdf_path=urdf_path.resolve(),
        name=str(spec.get("name", "robot")),
        base_link=base_link,
        base_size_m=size,
        base_body_x_m=None if body_x is None else np.asarray(body_x, float),
        base_mass_kg=mass,
        base2arm=base2arm,
        arm_base_link=arm_base,
        joint_names=joint_names,
        q_lower=lo,
        q_upper=hi,
        qd_max=qd,
        q_home=q_home,
        flange_link=flange,
        nozzle_link=tool_link,
        flange2nozzle=flange2nozzle,
        nozzle_diameter_m=float(tool["nozzle_diameter_m"]),
        base_v_max_mps=np.asarray(base["v_max_mps"], float),
        base_omega_max_radps=float(base["omega_max_radps"]),
    )
    pairs, in_contact_at_home = find_collision_pairs(
        model,
        n_samples=int(coll.get("samples", 2000)),
        always_fraction=float(coll.get("always_fraction", 0.95)),
        seed=int(coll.get("seed", 0)),
    )
    if in_contact_at_home:
        raise InputError(f"q_home {q_home.tolist()} puts links in collision: {in_contact_at_home}", key="arm.q_home")
    model.collision_pairs = pairs
    (out_dir / "collisions.json").write_text(json.dumps([list(p) for p in pairs], indent=1) + "\n")
    model.save(out_dir / "robot.json")
    return model
