"""Stage ``robot``: assemble the mobile manipulator into one URDF that every other stage loads.

Files: ``robot.urdf`` (root link = the base box; the arm below a fixed ``base2arm`` joint; a fixed
``nozzle`` link on the flange), ``meshes/`` (copied, so the artifact is self-contained),
``collisions.json`` (the self-collision pairs; placo reads it beside the URDF), ``robot.json``
(:class:`armstone.robot.RobotModel`) and ``summary.json`` (limits, home pose, masses, reach).
placo, pinocchio (``package_dirs=[artifact folder]``) and pybullet all load ``robot.urdf``.
"""

import math

from pydantic import Field

from armstone.pipeline.files import InputFile
from armstone.pipeline.stage import StageConfig, StageContext, StageDef
from armstone.pipeline.units import Metres, Radians, RadiansPerSecond


class ArmConfig(StageConfig):
    """The arm: its URDF, the links it is attached and tooled by, limits and home."""

    urdf: str = Field("pybullet_data://xarm/xarm6_robot.urdf", description="arm URDF: 'pybullet_data://<path>' "
                      "(inside the pybullet_data package) or an absolute path (default: the xArm6 pybullet ships)")
    urdf_file: InputFile | None = Field(None, description="arm URDF relative to the YAML file that names it; wins "
                                        "over 'urdf', and its content is part of the artifact key")
    package_dirs: list[str] = Field(default_factory=list, description="extra folders searched for package:// meshes")
    base_link: str = Field("link_base", description="the arm's root link, bolted to the mobile base")
    flange_link: str = Field("link6", description="the arm's last link; the nozzle is fixed on it")
    q_lower: list[Radians] | None = Field(None, description="joint lower limits, rad (default: the URDF's)")
    q_upper: list[Radians] | None = Field(None, description="joint upper limits, rad (default: the URDF's)")
    qd_max: list[RadiansPerSecond] | None = Field(None, description="joint speed limits, rad/s (default: the URDF's)")
    q_home: list[Radians] = Field([0.0, -0.2, -0.45, 0.0, 0.65, 0.0], description="home configuration, rad (chosen "
                                  "here: nozzle straight down, 16 cm above the floor, clear of the base)")


class BaseConfig(StageConfig):
    """The mobile base: a box on the floor."""

    link: str = Field("mobile_base", description="name of the base link (the URDF's root)")
    size_m: list[Metres] = Field([0.8, 0.62, 0.3], min_length=3, max_length=3,
                                 description="collision box [length x, width y, height z], m (paper Sec. III-A)")
    mass_kg: float = Field(20.0, gt=0, description="base mass, kg (paper Sec. III-A: about 20 kg)")
    v_max_mps: list[float] = Field([0.5, 0.5], min_length=2, max_length=2,
                                   description="speed limits along base x and y, m/s (chosen here: 15x the 3 cm/s "
                                   "print speed of Sec. VI)")
    omega_max_radps: RadiansPerSecond = Field(1.0, gt=0, description="yaw-rate limit, rad/s (chosen here)")
    body_x_m: list[Metres] | None = Field(None, min_length=2, max_length=2,
                                          description="[x_min, x_max] of the collision body along base x when the "
                                          "arm stands in a bay in front of it, m (default: the whole length; "
                                          "size_m stays the planner's footprint)")


class MountConfig(StageConfig):
    """``base2arm``: where the arm's root link sits in the base frame."""

    xyz_m: list[Metres] = Field([0.5, 0.0, 0.05], min_length=3, max_length=3,
                                description="position, m (chosen here: front edge, low; the paper mounts the arm "
                                "at the bottom of the base to reach the ground, Sec. III-A)")
    rpy_rad: list[Radians] = Field([0.0, 0.0, 0.0], min_length=3, max_length=3, description="roll, pitch, yaw, rad")


class ToolConfig(StageConfig):
    """The nozzle tool frame on the flange."""

    link: str = Field("nozzle", description="name of the tool link")
    xyz_m: list[Metres] = Field([0.0, 0.0, 0.12], min_length=3, max_length=3,
                                description="tip position in the flange frame, m (chosen here: 12 cm extruder)")
    rpy_rad: list[Radians] = Field([0.0, 0.0, 0.0], min_length=3, max_length=3,
                                   description="tip orientation in the flange frame; z points out of the nozzle")
    nozzle_diameter_m: Metres = Field(0.006, gt=0, description="nozzle bore, m (paper Sec. III-A: 6 mm)")
    body_radius_m: Metres = Field(0.03, gt=0, description="radius of the extruder's collision cylinder, m (chosen here)")
    mass_kg: float = Field(0.8, gt=0, description="tool mass, kg (chosen here, within the 5 kg payload)")


class CollisionConfig(StageConfig):
    """Self-collision pairs and the mount check."""

    split_convex_parts: bool = Field(True, description="check each object of a multi-object OBJ collision mesh "
                                     "(a V-HACD decomposition) as its own convex part")
    samples: int = Field(2000, ge=0, description="random configurations used to find pairs always in contact")
    always_fraction: float = Field(0.95, gt=0, le=1, description="a pair in contact in at least this fraction of "
                                   "them is dropped (MoveIt setup assistant's convention)")
    mount_tolerance_m: Metres = Field(0.005, ge=0, description="how deep the arm's root link may sit in the base "
                                      "box before the mount is refused, m (chosen here)")
    seed: int = Field(0, description="seed of the sampler")


class RobotConfig(StageConfig):
    """The robot description (configs/robot/armstone.yaml documents each choice)."""

    name: str = Field("armstone", description="robot name")
    arm: ArmConfig = Field(default_factory=ArmConfig, description="the arm")
    base: BaseConfig = Field(default_factory=BaseConfig, description="the mobile base")
    mount: MountConfig = Field(default_factory=MountConfig, description="base2arm")
    tool: ToolConfig = Field(default_factory=ToolConfig, description="the nozzle")
    collision: CollisionConfig = Field(default_factory=CollisionConfig, description="self-collision pairs")


def run(ctx: StageContext[RobotConfig]) -> dict[str, float]:
    import numpy as np

    from armstone.robot.assemble import assemble_robot
    from armstone.robot.kinematics import ArmKinematics, WholeBodyKinematics

    spec = ctx.config.model_dump()
    if ctx.config.arm.urdf_file:
        spec["arm"]["urdf"] = ctx.config.arm.urdf_file
    model = assemble_robot(spec, ctx.out.dir)
    kin = ArmKinematics.from_model(model)
    home = WholeBodyKinematics.from_model(model).world2nozzle(np.zeros(3), model.q_home)
    reach = float(sum(np.linalg.norm(o[:3, 3]) for o in kin.joint_origins[2:]) + np.linalg.norm(kin.tip[:3, 3]))
    summary = {
        "name": model.name,
        "joints": [
            {"name": n, "lower_rad": float(lo), "upper_rad": float(hi), "qd_max_radps": float(v)}
            for n, lo, hi, v in zip(model.joint_names, model.q_lower, model.q_upper, model.qd_max)
        ],
        "links": kin.link_names + [model.nozzle_link],
        "base_size_m": model.base_size_m,
        "base2arm": model.base2arm,
        "flange2nozzle": model.flange2nozzle,
        "home_world2nozzle": home,
        "reach_from_shoulder_m": reach,
        "collision_pairs": len(model.collision_pairs),
    }
    ctx.out.save_json("summary.json", summary)
    return {
        "n_joints": float(model.n_joints),
        "collision_pairs": float(len(model.collision_pairs)),
        "reach_from_shoulder_m": reach,
        "home_nozzle_x_m": float(home[0, 3]),
        "home_nozzle_z_m": float(home[2, 3]),
        "mount_x_m": float(model.base2arm[0, 3]),
        "mount_z_m": float(model.base2arm[2, 3]),
        "nozzle_length_m": float(np.linalg.norm(model.flange2nozzle[:3, 3])),
        "home_nozzle_tilt_rad": float(math.acos(max(-1.0, min(1.0, -home[2, 2])))),
    }


STAGE = StageDef(name="robot", version="1", config=RobotConfig, run=run, doc=__doc__)
