"""pydantic ValidationError -> located problems: FILE:LINE: key.path: message."""

from __future__ import annotations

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
