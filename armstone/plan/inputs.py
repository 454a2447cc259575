"""Load what planning needs from the files of the task, reachability map and robot.

Each object reads its own file format (:meth:`PrintTask.load`, :meth:`PrintedVolume.load`,
:meth:`ReachabilityMap.load`, :meth:`RobotModel.load`); this module only composes them, and keeps
the last loaded inputs per process (:func:`load_inputs_cached`) for the tcpp, smooth and regions
stages, whose workers plan several layers from the same files.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

from armstone.plan.problem import LayerProblem, ValiditySpec, build_footprint, task_problems

if TYPE_CHECKING:
    from armstone.reach import ReachabilityMap
    from armstone.robot import RobotModel
    from armstone.task import FootprintMap, PrintTask


@dataclass
class PlanInputs:
    """The task, robot, reachability map and footprint map of one planning run."""

    task: PrintTask
    model: RobotModel
    reach: ReachabilityMap
    footprint: FootprintMap
    spec: ValiditySpec

    def problems(self, layers: list[int] | None = None) -> dict[int, LayerProblem]:
        """Layer problems by index (all layers when None)."""
        return task_problems(self.task, self.reach, self.footprint, self.spec, layers)


def load_inputs(
    task_path: str | Path, volume_path: str | Path, rm_path: str | Path, robot_path: str | Path, spec: ValiditySpec
) -> PlanInputs:
    """Read the four files and build the footprint map of the robot's base over the whole print."""
    from armstone.reach import ReachabilityMap
    from armstone.robot import RobotModel
    from armstone.task import PrintedVolume, PrintTask

    import numpy as np

    from armstone.errors import InputError

    task = PrintTask.load(task_path)
    model = RobotModel.load(robot_path)
    reach = ReachabilityMap.load(rm_path)
    if not np.allclose(reach.base2arm, model.base2arm, atol=1e-9):
        raise InputError(
            f"the reachability map was built for another arm mount (base2arm translation "
            f"{np.round(reach.base2arm[:3, 3], 4).tolist()} m, the robot's "
            f"{np.round(model.base2arm[:3, 3], 4).tolist()} m): rebuild the map from this robot", file=rm_path)
    try:
        reach = reach.restricted(resolve_branch(spec.branch, model))
    except ValueError as exc:
        raise InputError(str(exc), file=rm_path) from exc
    volume = PrintedVolume.load(volume_path)
    try:
        footprint = build_footprint(volume, model.base_size_m, spec)
    except ValueError as exc:  # a print taller than the base clears under the perimeter check
        raise InputError(f"{exc} (tcpp validity.footprint_check, validity.base_clearance_m)", file=volume_path) from exc
    return PlanInputs(task, model, reach, footprint, spec)


def resolve_branch(branch: str, model: RobotModel) -> str | None:
    """The IK branch class a spec's ``branch`` names: ``"home"`` -> ``q_home``'s, ``"any"`` -> None.

    Raises
    ------
    ValueError
        If ``branch`` is neither of those nor a class name.
    """
    from armstone.robot.branch_names import BRANCH_NAMES, branch_id
    from armstone.robot.branches import branch_classes
    from armstone.robot.kinematics import ArmKinematics

    if branch == "any":
        return None
    if branch == "home":
        return BRANCH_NAMES[int(branch_classes(ArmKinematics.from_model(model), model.q_home))]
    branch_id(branch)
    return branch


# The last loaded inputs of this process, keyed by the (immutable) files and the validity spec: a
# worker that plans several layers reads the files and builds the footprint map once.
_LOADED: dict = {}


def load_inputs_cached(task_dir: str | Path, irm_dir: str | Path, robot_dir: str | Path, spec: ValiditySpec) -> PlanInputs:
    """:func:`load_inputs` of the artifact folders of the task (task and printed volume), the
    reachability map and the robot, reusing this process's last result for the same folders and spec."""
    from armstone.reach import ReachabilityMap
    from armstone.robot import RobotModel
    from armstone.task import PrintedVolume, PrintTask

    key = (str(task_dir), str(irm_dir), str(robot_dir), spec)
    if key not in _LOADED:
        _LOADED.clear()
        _LOADED[key] = load_inputs(Path(task_dir) / PrintTask.FILE, Path(task_dir) / PrintedVolume.FILE,
                                   Path(irm_dir) / ReachabilityMap.FILE, Path(robot_dir) / RobotModel.FILE, spec)
    return _LOADED[key]
