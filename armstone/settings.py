"""One definition per setting: a domain settings dataclass field carries its default, unit, bounds
and documentation (with the number's provenance), and the stage's config is derived from it
(:func:`armstone.pipeline.settings_model.config_model`), never written a second time.

::

    @dataclass(frozen=True)
    class SmoothSettings:
        relax_samples: int = setting(15, ge=1, doc="m, relax candidates per node and pass (paper Sec. IV-A: 15)")

        def __post_init__(self) -> None:
            check_settings(self)

Only the standard library is imported here: the domain packages use it without the engine.

A settings module writes its annotations as objects, not strings (no ``from __future__ import
annotations``): the stage configs read them with ``typing.get_type_hints`` on every command, and a
string costs a compile and an eval each (``tests/unit/test_registry_imports.py``).
"""

from __future__ import annotations

import copy
import dataclasses
import math
from typing import Any

#: Units a setting may name; the stage config parses strings in them ("3 cm" for metres).
UNITS = ("m", "s", "rad", "m/s", "rad/s", "m/s^2", "Hz")
_BOUNDS = ("ge", "gt", "le", "lt")


def setting(default: Any, *, doc: str, unit: str | None = None, ge: float | None = None, gt: float | None = None,
            le: float | None = None, lt: float | None = None) -> Any:
    """A dataclass field with its documentation, unit and bounds as metadata.

    Parameters
    ----------
    default
        The value (a list or dict default is copied for each instance).
    doc : str
        What it is and where the number comes from (paper section, the authors' code, "chosen here: why").
    unit : str, optional
        One of :data:`UNITS` for a physical quantity.
    ge, gt, le, lt : float, optional
        Bounds, checked by :func:`check_settings` and by the derived stage config.
    """
    if not doc:
        raise ValueError("a setting needs its documentation")
    if unit is not None and unit not in UNITS:
        raise ValueError(f"unit {unit!r} is not one of {', '.join(UNITS)}")
    bounds = {k: v for k, v in (("ge", ge), ("gt", gt), ("le", le), ("lt", lt)) if v is not None}
    meta = {"doc": doc, "unit": unit, "bounds": bounds}
    if isinstance(default, list | dict | set):
        return dataclasses.field(default_factory=lambda: copy.deepcopy(default), metadata=meta)
    return dataclasses.field(default=default, metadata=meta)


def setting_fields(cls: type) -> list[dataclasses.Field]:
    """The fields of settings dataclass ``cls`` defined with :func:`setting`."""
    return [f for f in dataclasses.fields(cls) if "doc" in f.metadata]


def _values(value: Any) -> list[float]:
    if isinstance(value, bool) or value is None or isinstance(value, str):
        return []
    if isinstance(value, int | float):
        return [float(value)]
    if isinstance(value, list | tuple):
        return [v for item in value for v in _values(item)]
    return []


def out_of_bounds(value: Any, bounds: dict[str, float]) -> float | None:
    """The first number in ``value`` (each element of a list or tuple) that is outside ``bounds`` or not
    finite; None when all are inside."""
    for v in _values(value):
        if (not math.isfinite(v) or ("ge" in bounds and not v >= bounds["ge"]) or ("gt" in bounds and not v > bounds["gt"])
                or ("le" in bounds and not v <= bounds["le"]) or ("lt" in bounds and not v < bounds["lt"])):
            return v
    return None


def spell_bounds(bounds: dict[str, float]) -> str:
    """``"ge 1, le 10"`` (``"finite"`` without bounds)."""
    return ", ".join(f"{k} {b}" for k, b in bounds.items()) or "finite"


def check_settings(obj: Any) -> None:
    """Raise ``ValueError`` naming the field when a value of dataclass ``obj`` is outside its bounds
    (each element of a list or tuple is checked) or not finite."""
    for f in setting_fields(type(obj)):
        bounds = f.metadata["bounds"]
        if out_of_bounds(getattr(obj, f.name), bounds) is not None:
            raise ValueError(f"{type(obj).__name__}.{f.name} = {getattr(obj, f.name)!r}: must be {spell_bounds(bounds)}")
