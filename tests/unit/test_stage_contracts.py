"""The files one stage writes for the next are owned by domain classes, not spelled in stage modules.

- No stage module holds, as a string literal in its code (docstrings and ``doc=``/``description=``
  texts aside), a file name or an npz key of a file that another stage writes.
- Each such class reads strictly: a missing file or key is an error naming the artifact.
"""

from __future__ import annotations

import ast
import re
from pathlib import Path

import numpy as np
import pytest

from armstone.errors import ArtifactContentError
from armstone.evaluate import files as evaluation_files
from armstone.evaluate.files import EvaluationDoc, LayerEvaluationFiles
from armstone.plan.path import BasePath, Transits
from armstone.plan.problem import ValiditySpec
from armstone.plan.reference import BaseReference
from armstone.plan.regions import FeasibleRegions
from armstone.reach.map import ReachabilityMap
from armstone.robot.model import RobotModel
from armstone.sim.bead import DepositedBead
from armstone.sim.trace import SimTrace
from armstone.stages import STAGE_MODULES
from armstone.task.print_task import PrintTask
from armstone.task.volume import PrintedVolume

ROOT = Path(__file__).resolve().parents[2]

#: Stage -> the file names its artifact holds for other stages (each from the class that owns it).
WRITES: dict[str, set[str]] = {
    "slice": {PrintTask.FILE, PrintedVolume.FILE},
    "robot": {RobotModel.FILE},
    "irm": {ReachabilityMap.FILE},
    "tcpp": {BasePath.FILE, Transits.FILE, ValiditySpec.FILE},
    "smooth": {BaseReference.FILE, ValiditySpec.FILE},
    "regions": {FeasibleRegions.FILE},
    "simulate": {SimTrace.FILE, SimTrace.TIMINGS_FILE, DepositedBead.FILE},
    "evaluate": {*LayerEvaluationFiles.FILES.values(), EvaluationDoc.FILE, EvaluationDoc.TIMINGS_FILE},
    "export": set(),  # the ROS 2 bag is for people and ROS tools, no stage reads it
}
#: Stage -> npz keys another stage would read (the evaluation's, which the report draws).
KEYS: dict[str, set[str]] = {
    "evaluate": {*evaluation_files.PAIRED_KEYS, *evaluation_files.SPACING_KEYS, *evaluation_files.SERIES_KEYS,
                 *evaluation_files.ICP_KEYS, *evaluation_files.TIMINGS_KEYS},
}
_TEXT_KEYWORDS = {"doc", "description", "help"}


def _code_literals(path: Path) -> set[str]:
    """String constants of a module's code: no docstrings, no doc/description/help texts."""
    tree = ast.parse(path.read_text(), str(path))
    skip: set[int] = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Module | ast.ClassDef | ast.FunctionDef | ast.AsyncFunctionDef) and node.body:
            first = node.body[0]
            if isinstance(first, ast.Expr) and isinstance(first.value, ast.Constant):
                skip.add(id(first.value))
        if isinstance(node, ast.keyword) and node.arg in _TEXT_KEYWORDS:
            skip.update(id(n) for n in ast.walk(node.value))
    return {n.value for n in ast.walk(tree)
            if isinstance(n, ast.Constant) and isinstance(n.value, str) and id(n) not in skip}


def _mentions(literal: str, name: str) -> bool:
    return re.search(rf"(^|[/\s`'\"(]){re.escape(name)}($|[\s`'\")])", literal) is not None


def test_every_stage_is_listed() -> None:
    assert set(WRITES) | {"report"} == set(STAGE_MODULES)


def test_the_check_sees_an_f_string_file_name(tmp_path: Path) -> None:
    mod = tmp_path / "m.py"
    mod.write_text('"""doc: layer<L>/reference.npz"""\nname = f"layer{L}/reference.npz"\nFIELD = Field(1, description="x.npz")\n')
    lits = _code_literals(mod)
    assert any(_mentions(s, "reference.npz") for s in lits)
    assert not any(_mentions(s, "x.npz") for s in lits)


@pytest.mark.parametrize("stage", sorted(STAGE_MODULES))
def test_no_stage_spells_another_stages_files_or_keys(stage: str) -> None:
    path = ROOT / (STAGE_MODULES[stage].replace(".", "/") + ".py")
    literals = _code_literals(path)
    own = WRITES.get(stage, set())
    foreign = {name for other, names in WRITES.items() if other != stage for name in names} - own
    assert sorted(n for n in foreign if any(_mentions(s, n) for s in literals)) == []
    foreign_keys = {k for other, keys in KEYS.items() if other != stage for k in keys}
    assert sorted(foreign_keys & literals) == []


def _layer_files(layer: int = 1) -> LayerEvaluationFiles:
    n = 4
    return LayerEvaluationFiles(
        layer=layer,
        paired={"index": np.arange(n), "ref_xyz": np.zeros((n, 3)), "exec_xyz": np.ones((n, 3)),
                "aligned_xyz": np.ones((n, 3)), "t_s": np.arange(n, dtype=float)},
        spacing={"index": np.arange(2), "neighbour": np.arange(2), "ref_m": np.ones(2), "exec_m": np.ones(2),
                 "nominal_m": np.asarray(0.01), "bead_width_m": np.asarray(0.006)},
        series={k: np.zeros(n) for k in evaluation_files.SERIES_KEYS},
        solve_time_s=np.full(3, 0.01),
        icp={"ref2exec": np.eye(4), "init": np.eye(4), "distances_m": np.zeros(n), "index": np.arange(n)},
    )


def test_layer_evaluation_round_trips_and_a_missing_key_names_the_evaluation(tmp_path: Path) -> None:
    files = _layer_files()
    files.save(tmp_path)
    back = LayerEvaluationFiles.load(tmp_path, 1, what="evaluation abc")
    for part in ("paired", "spacing", "series", "icp"):
        got, want = getattr(back, part), getattr(files, part)
        assert set(got) == set(want) and all(np.array_equal(got[k], want[k]) for k in want)
    # a series file without one of the keys the report draws: an error, not zeros
    series = dict(np.load(tmp_path / "layer1" / "series.npz"))
    del series["ee_err_m"]
    np.savez(tmp_path / "layer1" / "series.npz", **series)
    with pytest.raises(ArtifactContentError, match=r"evaluation abc, layer 1: .*series\.npz has no 'ee_err_m'"):
        LayerEvaluationFiles.load(tmp_path, 1, what="evaluation abc")
    with pytest.raises(ArtifactContentError, match=r"evaluation abc, layer 2: .*paired\.npz is missing"):
        LayerEvaluationFiles.load(tmp_path, 2, what="evaluation abc")


def test_writing_a_layer_without_a_key_the_report_draws_is_refused(tmp_path: Path) -> None:
    files = _layer_files()
    del files.series["base_true"]
    with pytest.raises(ValueError, match="base_true"):
        files.save(tmp_path)


def test_evaluation_doc_requires_its_keys(tmp_path: Path) -> None:
    doc = {"labels": {}, "region_frame": "world", "task": {"key": "t"}, "simulate": {"key": "s"}, "inputs": {},
           "layers": {"0": {"metrics": {"ee_mean_mm": float("nan")}, "status": {}}}, "registration": {},
           "summary": {}}
    EvaluationDoc(doc, {"layers": {}, "summary": {}}).save(tmp_path)
    back = EvaluationDoc.load(tmp_path)
    assert back.layers() == [0] and back.doc["layers"]["0"]["metrics"]["ee_mean_mm"] is None  # strict JSON
    (tmp_path / "evaluation.json").write_text((tmp_path / "evaluation.json").read_text().replace('"labels"', '"label"'))
    with pytest.raises(ArtifactContentError, match="has no 'labels'"):
        EvaluationDoc.load(tmp_path)


def test_a_missing_layer_file_names_the_artifact_and_layer(tmp_path: Path) -> None:
    for cls in (BasePath, BaseReference, FeasibleRegions, SimTrace, DepositedBead):
        with pytest.raises(ArtifactContentError, match=rf"{cls.WHAT} of layer 3: .*layer3/{cls.FILE} is missing"):
            cls.load_layer(tmp_path, 3)
    for cls in (PrintTask, PrintedVolume, ReachabilityMap, RobotModel, Transits, ValiditySpec):
        with pytest.raises(ArtifactContentError, match=rf"{cls.WHAT}: .*{cls.FILE} is missing"):
            cls.load_dir(tmp_path)


def test_a_missing_npz_key_names_the_artifact(tmp_path: Path) -> None:
    ref = BaseReference(layer=0, t_s=np.arange(3.0), xyyaw=np.zeros((3, 3)), s_m=np.arange(3.0), rate_hz=30.0,
                        nodes=np.zeros((2, 4)), nodes_shortcut=np.zeros((2, 4)), stats={})
    path = BaseReference.layer_path(tmp_path, 0)
    path.parent.mkdir(parents=True)
    ref.save(path)
    assert np.array_equal(BaseReference.load_layer(tmp_path, 0).t_s, ref.t_s)
    arrays = dict(np.load(path))
    del arrays["xyyaw"]
    np.savez(path, **arrays)
    with pytest.raises(ArtifactContentError, match=r"the base reference: .*reference\.npz has no 'xyyaw'"):
        BaseReference.load_layer(tmp_path, 0)
