"""Checks before heavy work: a part's size in its unit against the workspace, with the likely unit."""

from __future__ import annotations

import numpy as np
import pytest

from armstone.errors import InputError
from armstone.task.sanity import PartLimits, Workspace, check_part_size

LIMITS = PartLimits(Workspace((-5, -5), (5, 5), 2.0), min_width_m=0.012, min_height_m=0.003, lift_m=0.01)
SLAB_MM = np.array([1561.0, 834.0, 36.6])  # a 1.5 m slab's numbers in its millimetre STL


def test_a_part_that_fits_passes() -> None:
    check_part_size(SLAB_MM, "mm", LIMITS, "slab.stl")
    check_part_size(SLAB_MM / 1000, "m", LIMITS, "slab.stl")


def test_millimetres_read_as_metres() -> None:
    with pytest.raises(InputError) as err:
        check_part_size(SLAB_MM, "m", LIMITS, "slab.stl")
    e = err.value
    assert e.key == "source.unit" and e.file == "slab.stl"
    assert e.message.startswith("the part is 1561 m x 834 m x 37 m in unit: m, larger than the world")
    assert "did you mean unit: mm (1.56 m x 834 mm x 36.6 mm)?" in e.message


def test_metres_read_as_millimetres() -> None:
    with pytest.raises(InputError) as err:
        check_part_size(SLAB_MM / 1000, "mm", LIMITS, "slab.stl")
    assert "in unit: mm, too small to print" in err.value.message
    assert "did you mean unit: m (1.56 m x 834 mm x 36.6 mm)?" in err.value.message


def test_several_units_fit_and_the_likeliest_comes_first() -> None:
    part = np.array([40.0, 30.0, 2.0])  # 2 mm tall in mm: too thin for a layer; in cm or inches it fits
    with pytest.raises(InputError) as err:
        check_part_size(part, "mm", LIMITS, "p.stl")
    msg = err.value.message
    # the likeliest: the size nearest a metre, the scale this robot prints at
    assert "did you mean unit: in (1.02 m x 762 mm x 50.8 mm)? unit: cm would give 400 mm x 300 mm x 20 mm." in msg


def test_too_tall_for_the_reach_and_no_unit_fits() -> None:
    with pytest.raises(InputError, match="nozzle up to 2.00 m.*no unit makes it fit"):
        check_part_size(np.array([20.0, 20.0, 3000.0]), "mm", LIMITS, "tower.stl")  # tall and thin: never


def test_not_finite() -> None:
    with pytest.raises(InputError, match="not finite"):
        check_part_size(np.array([1.0, np.nan, 1.0]), "mm", LIMITS, "nan.stl")


@pytest.mark.parametrize("suffix,ascii_stl", [("stl", False), ("stl", True), ("obj", False)])
def test_vertices_read_without_trimesh_match_trimesh(tmp_path, suffix: str, ascii_stl: bool) -> None:
    import trimesh

    from armstone.task.mesh_vertices import read_vertices

    mesh = trimesh.creation.annulus(r_min=100, r_max=250, height=30, sections=17).apply_translation([5, -7, 2])
    path = tmp_path / f"part.{suffix}"
    if ascii_stl:
        path.write_text(trimesh.exchange.stl.export_stl_ascii(mesh))
    else:
        mesh.export(path)
    v = read_vertices(path)
    np.testing.assert_allclose([v.min(axis=0), v.max(axis=0)], mesh.bounds, atol=1e-4)
    assert read_vertices(tmp_path / "missing.stl") is None
    (tmp_path / "part.ply").write_bytes(b"ply\n")
    assert read_vertices(tmp_path / "part.ply") is None  # left to trimesh


def test_a_wrong_unit_is_refused_before_trimesh_is_imported() -> None:
    """The check must not wait for trimesh and scipy to load (seconds on a busy machine)."""
    import subprocess
    import sys
    from pathlib import Path

    slab = Path(__file__).resolve().parents[3] / "tasks" / "examples" / "slab.stl"
    code = (
        "import sys\n"
        "from armstone.errors import InputError\n"
        "from armstone.stages.slice import SliceConfig, build_task\n"
        f"cfg = SliceConfig.model_validate({{'name': 's', 'source': {{'kind': 'mesh', 'file': {str(slab)!r}, "
        "'unit': 'm', 'pattern': {'kind': 'area_fill'}}})\n"
        "try:\n    build_task(cfg)\nexcept InputError as e:\n    print(e.key, 'trimesh' in sys.modules, 'scipy' in sys.modules)\n"
    )
    out = subprocess.run([sys.executable, "-c", code], text=True, capture_output=True, timeout=120)
    assert out.stdout.split() == ["source.unit", "False", "False"], out.stdout + out.stderr
