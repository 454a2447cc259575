"""pydantic ValidationError -> located problems: FILE:LINE: key.path: message.

Also :func:`nonfinite_problems`: no number in a config may be infinite or NaN (``.inf``, ``1e400``,
``"1e400 m"``), whatever model it belongs to; each is reported where it was set.
"""

from __future__ import annotations

import math
from typing import Any

from pydantic import BaseModel, ValidationError

from armstone.errors import InputError
from armstone.pipeline.schema import fields_at, suggest
from armstone.pipeline.yamlsrc import KeyPath, Located


def _data_path(data: Any, loc: tuple[Any, ...]) -> KeyPath:
    """The error location as a path in the data (drops union tags that are not keys)."""
    out: list[Any] = []
    obj = data
    for comp in loc:
        if isinstance(obj, dict) and comp in obj:
            out.append(comp)
            obj = obj[comp]
        elif isinstance(obj, list) and isinstance(comp, int) and comp < len(obj):
            out.append(comp)
            obj = obj[comp]
        elif isinstance(obj, dict) and comp not in obj and comp == loc[-1]:
            out.append(comp)
            obj = None
        # anything else is a union member's tag: not part of what the user wrote
    return tuple(out)


def validation_problems(exc: ValidationError, located: Located, model: type[BaseModel],
                        prefix: str | None = None) -> list[InputError]:
    """One :class:`InputError` per pydantic error, located in the source that set the value."""
    problems: list[InputError] = []
    seen: set[tuple[KeyPath, str]] = set()
    for e in exc.errors(include_url=False):
        path = _data_path(located.data, tuple(e["loc"]))
        kind = e["type"]
        if kind == "extra_forbidden":
            names = fields_at(model, path[:-1]) or set()
            msg = f"unknown key {path[-1]!r}{suggest(str(path[-1]), names)}"
        elif kind == "missing":
            msg = "required key is missing"
        else:
            msg = str(e["msg"]).removeprefix("Value error, ")
            if "input" in e and not isinstance(e["input"], dict | list) and f"got {e['input']!r}" not in msg:
                msg += f" (got {e['input']!r})"
        if (path, msg) in seen:
            continue
        seen.add((path, msg))
        where = located.loc(path)
        key = ".".join(str(p) for p in ((prefix,) if prefix else ()) + path) or None
        problems.append(InputError(msg, file=where.file if where else None, line=where.line if where else None, key=key))
    return problems


def _nonfinite(value: Any, path: KeyPath) -> list[tuple[KeyPath, float]]:
    if isinstance(value, bool):
        return []
    if isinstance(value, float):
        return [] if math.isfinite(value) else [(path, value)]
    if isinstance(value, BaseModel):
        return [hit for name in type(value).model_fields for hit in _nonfinite(getattr(value, name), (*path, name))]
    if isinstance(value, list | tuple):
        return [hit for i, v in enumerate(value) for hit in _nonfinite(v, (*path, i))]
    if isinstance(value, dict):
        return [hit for k, v in value.items() for hit in _nonfinite(v, (*path, k))]
    return []


def nonfinite_problems(model: BaseModel, located: Located, prefix: str | None = None) -> list[InputError]:
    """One :class:`InputError` per infinite or NaN number in a validated config model."""
    problems = []
    for path, value in _nonfinite(model, ()):
        where = located.loc(path)
        key = ".".join(str(p) for p in ((prefix,) if prefix else ()) + path) or None
        problems.append(InputError(f"Input should be a finite number (got {value!r})",
                                   file=where.file if where else None, line=where.line if where else None, key=key))
    return problems
