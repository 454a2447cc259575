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
