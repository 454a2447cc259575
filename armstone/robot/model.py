"""The assembled robot: one URDF plus the facts every stage needs, saved as ``robot.json``.

Frames (docs/dataflow.md): ``base`` has its origin at the centre of the footprint on the floor,
x forward, z up; the base's collision box spans ``[-L/2, L/2] x [-W/2, W/2] x [0, H]`` in it.
``arm`` is the arm's root link (``arm_base_link``, the xArm's ``link_base``) fixed in ``base`` by
``base2arm``. ``nozzle`` is the tool frame at the nozzle tip, fixed on the flange by
``flange2nozzle``, its z axis along the nozzle pointing out of it.

``robot.json`` sits next to ``robot.urdf``; paths in it are relative to its folder, so the pair
(with its ``meshes/`` folder and ``collisions.json``) can be moved or copied as a unit.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from armstone.errors import InputError
from armstone.io.artifact_files import FolderFile

FORMAT = "armstone.robot/1"


@dataclass
class RobotModel(FolderFile):
    """A mobile manipulator: planar holonomic base, a serial arm on it, a nozzle on the flange.

    Attributes
    ----------
    urdf_path : Path
        The assembled URDF (absolute once loaded). Root link = the mobile base.
    name : str
        Robot name (the URDF's ``<robot name>``).
    base_link : str
        Root link of the URDF: the mobile base (a box).
    base_size_m : ndarray, shape (3,)
        Base outline ``[length x, width y, height z]`` centred on the base frame; it spans
        ``z in [0, height]``. It is the planner's footprint, and the collision box unless
        ``base_body_x_m`` shortens it.
    base_mass_kg : float
        Mass of the base link.
    base2arm : ndarray, shape (4, 4)
        Pose of ``arm_base_link`` in the base frame (the mount).
    arm_base_link : str
        The arm's root link.
    joint_names : list of str
        The arm's movable joints from the arm base to the flange, in order.
    q_lower, q_upper : ndarray, shape (n_joints,)
        Joint position limits, rad.
    qd_max : ndarray, shape (n_joints,)
        Joint speed limits, rad/s.
    q_home : ndarray, shape (n_joints,)
        A collision-free configuration with the nozzle pointing down (IK seed, simulator start).
    flange_link, nozzle_link : str
        The arm's last link, and the tool link fixed on it.
    flange2nozzle : ndarray, shape (4, 4)
        Nozzle tip frame in the flange frame.
    nozzle_diameter_m : float
        Nozzle bore (the paper's 6 mm).
    base_v_max_mps : ndarray, shape (2,)
        Base speed limits along base x and base y.
    base_omega_max_radps : float
        Base yaw-rate limit.
    collision_pairs : list of (str, str)
        Link pairs checked for self-collision (the non-adjacent ones that are not always in contact);
        also written as ``collisions.json`` beside the URDF, which placo reads by itself.
    base_body_x_m : ndarray, shape (2,), or None
        ``[x_min, x_max]`` of the base's collision body along base x, when the arm stands in a bay
        in front of it (width and height stay ``base_size_m``'s); None: the whole outline.
    """

    FILE = "robot.json"
    WHAT = "the robot"

    urdf_path: Path
    name: str
    base_link: str
    base_size_m: np.ndarray
    base_mass_kg: float
    base2arm: np.ndarray
    arm_base_link: str
    joint_names: list[str]
    q_lower: np.ndarray
    q_upper: np.ndarray
    qd_max: np.ndarray
    q_home: np.ndarray
    flange_link: str
    nozzle_link: str
    flange2nozzle: np.ndarray
    nozzle_diameter_m: float
    base_v_max_mps: np.ndarray
    base_omega_max_radps: float
    collision_pairs: list[tuple[str, str]] = field(default_factory=list)
    base_body_x_m: np.ndarray | None = None

    # ------------------------------------------------------------------ geometry helpers
    @property
    def n_joints(self) -> int:
        return len(self.joint_names)

    @property
    def package_dir(self) -> Path:
        """The folder mesh paths in the URDF are relative to (give it to pinocchio)."""
        return self.urdf_path.parent

    def footprint_corners_xy(self) -> np.ndarray:
        """Corners of the base box in the base frame, counter-clockwise. Shape (4, 2), metres."""
        hx, hy = 0.5 * self.base_size_m[0], 0.5 * self.base_size_m[1]
        return np.array([[hx, hy], [-hx, hy], [-hx, -hy], [hx, -hy]])

    def base_body_size_m(self) -> np.ndarray:
        """Size of the base's collision box ``[length, width, height]``. Shape (3,), metres."""
        size = np.asarray(self.base_size_m, float).copy()
        if self.base_body_x_m is not None:
            size[0] = float(self.base_body_x_m[1] - self.base_body_x_m[0])
        return size

    def base2box_centre(self) -> np.ndarray:
        """Pose of the base's collision box centre in the base frame (it sits on the floor). Shape (4, 4)."""
        T = np.eye(4)
        T[2, 3] = 0.5 * self.base_size_m[2]
        if self.base_body_x_m is not None:
            T[0, 3] = 0.5 * float(self.base_body_x_m[0] + self.base_body_x_m[1])
        return T

    def pinocchio_model(self, floating_base: bool = False) -> Any:
        """``pinocchio.Model`` of the URDF (fixed base, or with a free-flyer root when asked)."""
        import pinocchio as pin

        if floating_base:
            return pin.buildModelFromUrdf(str(self.urdf_path), pin.JointModelFreeFlyer())
        return pin.buildModelFromUrdf(str(self.urdf_path))

    def pinocchio_geometry(self, model: Any, kind: str = "collision") -> Any:
        """``pinocchio.GeometryModel`` of the URDF's collision (or visual) meshes."""
        import pinocchio as pin

        gtype = pin.GeometryType.COLLISION if kind == "collision" else pin.GeometryType.VISUAL
        return pin.buildGeomFromUrdf(model, str(self.urdf_path), gtype, package_dirs=[str(self.package_dir)])

    # ------------------------------------------------------------------ persistence
    def to_dict(self, relative_to: Path | None = None) -> dict[str, Any]:
        urdf = self.urdf_path
        if relative_to is not None:
            try:
                urdf = self.urdf_path.resolve().relative_to(relative_to.resolve())
            except ValueError:
                urdf = self.urdf_path.resolve()
        return {
            "format": FORMAT,
            "urdf": str(urdf),
            "name": self.name,
            "base_link": self.base_link,
            "base_size_m": self.base_size_m.tolist(),
            "base_mass_kg": float(self.base_mass_kg),
            "base2arm": self.base2arm.tolist(),
            "arm_base_link": self.arm_base_link,
            "joint_names": list(self.joint_names),
            "q_lower": self.q_lower.tolist(),
            "q_upper": self.q_upper.tolist(),
            "qd_max": self.qd_max.tolist(),
            "q_home": self.q_home.tolist(),
            "flange_link": self.flange_link,
            "nozzle_link": self.nozzle_link,
            "flange2nozzle": self.flange2nozzle.tolist(),
            "nozzle_diameter_m": float(self.nozzle_diameter_m),
            "base_v_max_mps": self.base_v_max_mps.tolist(),
            "base_omega_max_radps": float(self.base_omega_max_radps),
            "collision_pairs": [list(p) for p in self.collision_pairs],
        } | ({} if self.base_body_x_m is None else {"base_body_x_m": np.asarray(self.base_body_x_m, float).tolist()})

    def save(self, path: str | Path) -> Path:
        """Write ``robot.json`` (the URDF path stored relative to the JSON's folder when inside it)."""
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(json.dumps(self.to_dict(relative_to=path.parent), indent=2, sort_keys=True) + "\n")
        return path

    @classmethod
    def load(cls, path: str | Path) -> RobotModel:
        """Read ``robot.json``; the URDF it names must exist.

        Raises
        ------
        InputError
            If the file is missing, not JSON, of another format, or lacks a key.
        """
        path = Path(path)
        try:
            d = json.loads(path.read_text())
        except FileNotFoundError as exc:
            raise InputError("robot model file does not exist", file=path) from exc
        except json.JSONDecodeError as exc:
            raise InputError(f"not valid JSON: {exc.msg}", file=path, line=exc.lineno) from exc
        if d.get("format") != FORMAT:
            raise InputError(f"expected format {FORMAT!r}, got {d.get('format')!r}", file=path)
        try:
            urdf = Path(d["urdf"])
            if not urdf.is_absolute():
                urdf = (path.parent / urdf).resolve()
            model = cls(
                urdf_path=urdf,
                name=d["name"],
                base_link=d["base_link"],
                base_size_m=np.asarray(d["base_size_m"], float),
                base_mass_kg=float(d["base_mass_kg"]),
                base2arm=np.asarray(d["base2arm"], float),
                arm_base_link=d["arm_base_link"],
                joint_names=list(d["joint_names"]),
                q_lower=np.asarray(d["q_lower"], float),
                q_upper=np.asarray(d["q_upper"], float),
                qd_max=np.asarray(d["qd_max"], float),
                q_home=np.asarray(d["q_home"], float),
                flange_link=d["flange_link"],
                nozzle_link=d["nozzle_link"],
                flange2nozzle=np.asarray(d["flange2nozzle"], float),
                nozzle_diameter_m=float(d["nozzle_diameter_m"]),
                base_v_max_mps=np.asarray(d["base_v_max_mps"], float),
                base_omega_max_radps=float(d["base_omega_max_radps"]),
                collision_pairs=[(a, b) for a, b in d.get("collision_pairs", [])],
                base_body_x_m=np.asarray(d["base_body_x_m"], float) if d.get("base_body_x_m") is not None else None,
            )
        except KeyError as exc:
            raise InputError(f"robot model lacks key {exc.args[0]!r}", file=path) from exc
        if not model.urdf_path.is_file():
            raise InputError(f"the URDF it names, {str(model.urdf_path)!r}, does not exist", file=path)
        return model
