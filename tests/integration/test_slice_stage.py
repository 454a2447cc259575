"""The `slice` stage end to end: the paper's tasks, a mesh and a G-code task, and bad input."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import yaml
from stage_runner import run_stage

from armstone.errors import InputError
from armstone.pipeline.store import Store
from armstone.stages.slice import STAGE
from armstone.task import PrintedVolume, PrintTask, sine_task

ROOT = Path(__file__).resolve().parents[2]
TASKS = ROOT / "tasks"
FILES = ("task.npz", "volume.npz", "top.png", "volume.stl", "volume.glb")


def task_config(name: str) -> dict:
    cfg = yaml.safe_load((TASKS / name).read_text())
    if "file" in cfg["source"]:  # run_stage takes the config as the engine hands it over: absolute paths
        cfg["source"]["file"] = str((TASKS / name).parent / cfg["source"]["file"])
    return cfg


def test_sine_stage_writes_the_task_and_its_volume(tmp_path: Path) -> None:
    art = run_stage(STAGE, task_config("sine.yaml"), {}, tmp_path)
    assert set(FILES) <= set(art.files())
    task = PrintTask.load(art.path("task.npz"))
    ref = sine_task()
    for a, b in zip(task.layers, ref.layers):
        np.testing.assert_array_equal(a.xyz_m, b.xyz_m)
    m = art.metrics
    assert m["layers"] == 2
    assert m["total_length_m"] == pytest.approx(36.8, rel=0.01)
    assert m["spacing_max_dev_m"] < 1e-4
    assert m["print_time_s"] == pytest.approx(m["total_length_m"] / 0.03)
    vol = PrintedVolume.load(art.path("volume.npz"))
    assert len(vol.beads) == 2 and vol.width_m == 0.006
    import trimesh

    scene = trimesh.load(art.path("volume.glb"))
    assert len(scene.geometry) == 2 and all(g.is_watertight for g in scene.geometry.values())
    # same config: the cached artifact; a fresh store: the same bytes
    assert run_stage(STAGE, task_config("sine.yaml"), {}, tmp_path).key == art.key
    again = run_stage(STAGE, task_config("sine.yaml"), {}, tmp_path / "other")
    for name in FILES:
        assert art.path(name).read_bytes() == again.path(name).read_bytes(), name


def test_bowtie_stage_meets_the_papers_layer_length(tmp_path: Path) -> None:
    from armstone.task import bowtie_task

    art = run_stage(STAGE, task_config("bowtie.yaml"), {}, tmp_path)
    # tasks/bowtie.yaml and the code builder other areas' tests use describe the same task
    task, ref = PrintTask.load(art.path("task.npz")), bowtie_task()
    for a, b in zip(task.layers, ref.layers):
        np.testing.assert_array_equal(a.xyz_m, b.xyz_m)
    m = art.metrics
    assert m["layers"] == 5
    for k in range(5):
        assert m[f"layer{k}.length_m"] == pytest.approx(51.93, rel=0.01)
        assert m[f"layer{k}.travel_length_m"] == 0.0
    assert m["bbox_x_max_m"] - m["bbox_x_min_m"] == pytest.approx(2.0, abs=0.01)


def _pipeline(tmp_path: Path, task_file: Path) -> Path:
    p = tmp_path / "pipe.yaml"
    p.write_text(yaml.safe_dump({"name": "t", "stages": {"task": {"uses": "slice", "config": str(task_file)}}}))
    return p


@pytest.mark.parametrize("example", ["ring.yaml", "rounded_wall.yaml", "racetrack.yaml"])
def test_example_tasks_through_a_pipeline(tmp_path: Path, example: str) -> None:
    """File paths in a task YAML resolve next to it (the engine's InputFile)."""
    from armstone.pipeline.progress import Reporter
    from armstone.pipeline.runner import Runner
    from armstone.pipeline.spec import load_pipeline
    from armstone.stages import registry

    pipe = load_pipeline(_pipeline(tmp_path, TASKS / "examples" / example), registry())
    store = Store(tmp_path / "store")
    Runner(store, Reporter(quiet=True)).run(pipe, runs_dir=tmp_path / "runs")
    (key,) = store.keys()
    art = store.lookup(key)
    task = PrintTask.load(art.path("task.npz"))
    assert task.n_layers == int(art.metrics["layers"]) >= 2
    if example == "rounded_wall.yaml":
        assert art.metrics["gcode.arcs"] == 16 and art.metrics["gcode.retractions"] > 0
        assert art.metrics["travel_length_m"] > 0  # travel between the perimeters, flagged
        assert {"External perimeter", "Perimeter"} <= set(task.feature_names)
    if example == "ring.yaml":
        assert art.metrics["travel_length_m"] == 0.0  # both bands of a layer in one continuous path


def _run_bad(tmp_path: Path, cfg: dict) -> InputError:
    with pytest.raises(InputError) as err:
        run_stage(STAGE, cfg, {}, tmp_path)
    store = Store(tmp_path / "store")
    assert store.keys() == []  # nothing written
    assert not any((tmp_path / "store" / "tmp").iterdir())
    return err.value


def _mesh_cfg(path: Path) -> dict:
    return {
        "name": "bad",
        "source": {"kind": "mesh", "file": str(path), "unit": "mm", "pattern": {"kind": "contour", "width_m": 0.02}},
    }


def test_bad_mesh_files(tmp_path: Path) -> None:
    import trimesh

    empty = tmp_path / "empty.stl"
    empty.write_text("solid empty\nendsolid empty\n")
    err = _run_bad(tmp_path / "a", _mesh_cfg(empty))
    assert err.file == str(empty)

    box = trimesh.creation.box(extents=[200, 200, 12])
    box.update_faces(np.arange(len(box.faces)) != 3)
    open_mesh = tmp_path / "open.stl"
    box.export(open_mesh)
    err = _run_bad(tmp_path / "b", _mesh_cfg(open_mesh))
    assert "not watertight" in err.message and err.file == str(open_mesh)

    low = trimesh.creation.box(extents=[200, 200, 12]).apply_translation([0, 0, 6])
    high = trimesh.creation.box(extents=[200, 200, 12]).apply_translation([0, 0, 40])
    gap = tmp_path / "gap.stl"
    trimesh.util.concatenate([low, high]).export(gap)
    err = _run_bad(tmp_path / "c", _mesh_cfg(gap))
    assert "no contour" in err.message


def test_gcode_without_extrusion_and_malformed(tmp_path: Path) -> None:
    travel = tmp_path / "travel.gcode"
    travel.write_text("G21\nG90\nG1 X10 Y10\nG1 X0\n")
    cfg = {"name": "g", "source": {"kind": "gcode", "file": str(travel)}}
    err = _run_bad(tmp_path / "a", cfg)
    assert "no move extrudes" in err.message and err.file == str(travel)
    broken = tmp_path / "broken.gcode"
    broken.write_text(";LAYER_CHANGE\nG1 X0 Y0 Z0.2\nG1 X5 E1\nG1 X5..0 E2\n")
    err = _run_bad(tmp_path / "b", {"name": "g", "source": {"kind": "gcode", "file": str(broken)}})
    assert err.located().startswith(f"{broken}:4: ")


def test_self_crossing_outline(tmp_path: Path) -> None:
    cfg = task_config("bowtie.yaml")
    cfg["source"]["layers"] = 1
    cfg["source"]["outline"] = {"kind": "polyline", "closed": True, "points_m": [[-1, -0.5], [1, 0.5], [1, -0.5], [-1, 0.5]]}
    err = _run_bad(tmp_path, cfg)
    assert "crosses itself" in err.message and err.key == "source.outline"


def test_task_outside_the_world(tmp_path: Path) -> None:
    cfg = task_config("sine.yaml")
    cfg["placement"] = {"xyz_m": [4.5, 0.0, 0.0]}
    err = _run_bad(tmp_path, cfg)
    assert err.key == "world_bounds" and "outside the world bounds" in err.message


def test_outline_too_tight_for_the_band(tmp_path: Path) -> None:
    cfg = task_config("sine.yaml")
    cfg["source"]["outline"] = {"kind": "sine", "length_m": 1.0, "amplitude_m": 0.2, "periods": 6}
    err = _run_bad(tmp_path, cfg)
    assert err.key == "source.outline" and "tighter than the band" in err.message


def test_config_errors_are_caught_at_validation(tmp_path: Path) -> None:
    from pydantic import ValidationError

    cfg = task_config("bowtie.yaml")
    cfg["source"]["outline"]["waist_height_m"] = 2.0
    with pytest.raises(ValidationError, match="waist_height_m"):
        run_stage(STAGE, cfg, {}, tmp_path)
    cfg = task_config("bowtie.yaml")
    cfg["source"]["pattern"]["kind"] = "spiral"
    with pytest.raises(ValidationError, match="cross_hatch"):
        run_stage(STAGE, cfg, {}, tmp_path)
    cfg = task_config("bowtie.yaml")
    cfg["speed_mps"] = "3 s"
    with pytest.raises(ValidationError, match="not a unit of m/s"):
        run_stage(STAGE, cfg, {}, tmp_path)


# ------------------------------------------------------------------ real files, wrong units
SLAB = TASKS / "examples" / "slab.stl"


def _slab_cfg(unit: str) -> dict:
    return {"name": "slab", "source": {"kind": "mesh", "file": str(SLAB), "unit": unit, "pattern": {"kind": "area_fill"}}}


@pytest.mark.parametrize("unit,likely", [("m", "mm"), ("in", "mm")])
def test_a_wrong_unit_is_refused_before_slicing(tmp_path: Path, monkeypatch: pytest.MonkeyPatch, unit: str,
                                                likely: str) -> None:
    import armstone.task.mesh_task as mt

    def no_slicing(*args, **kwargs):  # the refusal must come before any slice is cut
        raise AssertionError("sliced a part of the wrong size")

    monkeypatch.setattr(mt, "slice_mesh", no_slicing)
    err = _run_bad(tmp_path, _slab_cfg(unit))
    assert err.key == "source.unit" and err.file == str(SLAB)
    assert f"in unit: {unit}, larger than the world" in err.message and f"did you mean unit: {likely} (" in err.message


def test_metres_read_as_millimetres(tmp_path: Path) -> None:
    import trimesh

    metres = tmp_path / "slab_m.stl"
    trimesh.load(SLAB).apply_scale(1e-3).export(metres)
    cfg = _slab_cfg("mm")
    cfg["source"]["file"] = str(metres)
    err = _run_bad(tmp_path / "run", cfg)
    assert "in unit: mm, too small to print" in err.message and "did you mean unit: m (1.56 m" in err.message


def test_a_wrong_unit_through_the_command_line(tmp_path: Path) -> None:
    """As a user meets it: exit 2, FILE: key: message naming the unit, no traceback."""
    import os
    import subprocess
    import sys

    task = tmp_path / "slab.yaml"
    task.write_text(yaml.safe_dump(_slab_cfg("m")))
    pipe = _pipeline(tmp_path, task)
    env = {k: v for k, v in os.environ.items() if not k.startswith("ARMSTONE_")}
    r = subprocess.run([sys.executable, "-m", "armstone", "pipeline", "run", str(pipe), "--store", str(tmp_path / "s"),
                        "--runs-dir", str(tmp_path / "runs")], env=env, text=True, capture_output=True, timeout=300)
    assert r.returncode == 2, r.stdout + r.stderr
    assert f"{SLAB}: source.unit: the part is 1561 m x 834 m x 37 m in unit: m" in r.stderr
    assert "did you mean unit: mm" in r.stderr and "Traceback" not in r.stderr


def test_truncated_gcode_through_the_stage(tmp_path: Path) -> None:
    whole = (TASKS / "examples" / "rounded_wall.prusaslicer.gcode").read_text()
    cut = tmp_path / "cut.gcode"
    cut.write_text(whole[: whole.rindex(";LAYER_CHANGE") + 900])  # mid-line in the second layer
    cfg = {"name": "cut", "source": {"kind": "gcode", "file": str(cut)}}
    err = _run_bad(tmp_path / "a", cfg)
    assert err.file == str(cut) and err.line == whole[: whole.rindex(";LAYER_CHANGE") + 900].count("\n") + 1
    assert "cut short" in err.message and "source.truncated: warn" in err.message
    cfg["source"]["truncated"] = "warn"
    art = run_stage(STAGE, cfg, {}, tmp_path / "b")
    assert art.metrics["layers"] == 1 and art.metrics["gcode.truncated_layers_dropped"] == 1
    assert art.metrics["gcode.warnings"] >= 1
