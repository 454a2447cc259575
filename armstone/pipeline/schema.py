"""Walking a config model's schema by key path (for overrides and for error hints)."""

from __future__ import annotations

import difflib
import typing
from collections.abc import Mapping
from typing import Annotated, Any

from pydantic import BaseModel


def suggest(word: str, choices: set[str] | list[str]) -> str:
    """'; did you mean X?' for the closest choice, or ''."""
    hit = difflib.get_close_matches(str(word), sorted(map(str, choices)), n=1, cutoff=0.6)
    return f"; did you mean {hit[0]!r}?" if hit else ""


def members(tp: Any) -> list[Any]:
    """The concrete types an annotation may stand for (unwraps Annotated, Optional, unions)."""
    origin = typing.get_origin(tp)
    if origin is Annotated:
        return members(typing.get_args(tp)[0])
    if origin is typing.Union or type(tp).__name__ == "UnionType":
        out: list[Any] = []
        for a in typing.get_args(tp):
            out.extend(members(a))
        return out
    return [tp]


def _is_model(t: Any) -> bool:
    return isinstance(t, type) and issubclass(t, BaseModel)


def _is_open(t: Any) -> bool:
    origin = typing.get_origin(t) or t
    return t is Any or origin in (dict, Mapping) or (isinstance(origin, type) and issubclass(origin, Mapping))


def _dict_of_models(t: Any) -> Any:
    """The value type of ``dict[str, Model]`` (a mapping whose values have a schema), else None."""
    origin = typing.get_origin(t)
    if origin in (dict, Mapping) or (isinstance(origin, type) and issubclass(origin, Mapping)):
        args = typing.get_args(t)
        if len(args) == 2 and any(_is_model(m) for m in members(args[1])):
            return args[1]
    return None


def fields_at(cls: type[BaseModel], path: tuple[Any, ...]) -> set[str] | None:
    """Field names of the model(s) at ``path`` below ``cls`` (None when the schema is open there).

    A ``dict[str, Model]`` (a pipeline's stages) is walked through any key to its model."""
    types: list[Any] = [cls]
    for comp in path:
        nxt: list[Any] = []
        for tp in types:
            for t in members(tp):
                if _is_model(t) and str(comp) in t.model_fields:
                    nxt.append(t.model_fields[str(comp)].annotation)
                elif _dict_of_models(t) is not None:
                    nxt.append(_dict_of_models(t))
                elif _is_open(t):
                    return None
                elif typing.get_origin(t) in (list, tuple) and (isinstance(comp, int) or str(comp).isdigit()):
                    nxt.extend(typing.get_args(t)[:1])
        types = nxt
    names: set[str] = set()
    for tp in types:
        for t in members(tp):
            if _is_model(t):
                names.update(t.model_fields)
            elif _is_open(t):
                return None
    return names


def schema_has(cls: type[BaseModel], path: tuple[Any, ...]) -> tuple[bool, str]:
    """Whether ``path`` names a key of the schema; if not, a message saying where it went wrong."""
    types: list[Any] = [cls]
    for i, comp in enumerate(path):
        nxt: list[Any] = []
        seen: set[str] = set()
        leaf = False
        for tp in types:
            for t in members(tp):
                if _is_model(t):
                    seen.update(t.model_fields)
                    if str(comp) in t.model_fields:
                        nxt.append(t.model_fields[str(comp)].annotation)
                elif _is_open(t):
                    return True, ""
                elif typing.get_origin(t) in (list, tuple):
                    if str(comp).isdigit():
                        nxt.extend(typing.get_args(t)[:1] or [Any])
                else:
                    leaf = True
        if not nxt:
            where = ".".join(map(str, path[:i])) or "the stage's config"
            if leaf and not seen:
                return False, f"{where} is a value, not a mapping"
            return False, f"no key {comp!r} in {where}{suggest(str(comp), seen)}"
        types = nxt
    return True, ""
