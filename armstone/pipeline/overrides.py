"""``--set key.path=value`` overrides, typed by the stage's schema."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import yaml
from pydantic import BaseModel

from armstone.errors import InputError
from armstone.pipeline.schema import schema_has
from armstone.pipeline.yamlsrc import Loc, Located


@dataclass(frozen=True)
class Override:
    """One ``--set``: ``path`` starts with a stage name, or names a key every stage with it takes."""

    text: str
    path: tuple[str, ...]
    value: Any
    loc: Loc

    @staticmethod
    def parse_all(texts: list[str]) -> tuple[list[Override], list[InputError]]:
        out: list[Override] = []
        problems: list[InputError] = []
        for i, text in enumerate(texts, start=1):
            loc = Loc("--set", i)
            key, sep, raw = text.partition("=")
            path = tuple(p for p in key.strip().split("."))
            if not sep or not key.strip() or any(not p for p in path):
                problems.append(InputError(f"expected KEY.PATH=VALUE, got {text!r}", file=loc.file, line=loc.line))
                continue
            try:
                value = yaml.safe_load(raw) if raw.strip() else ""
            except yaml.YAMLError:
                value = raw
            out.append(Override(text, path, value, loc))
        return out, problems


def apply_overrides(merged: Located, overrides: list[Override], stage_name: str,
                    config: type[BaseModel]) -> list[InputError]:
    """Set each override that concerns ``stage_name`` into its merged config; return problems."""
    problems: list[InputError] = []
    for ov in overrides:
        if ov.path[0] == stage_name:
            sub = ov.path[1:]
            if not sub:
                problems.append(InputError("names a stage but no key in it", file=ov.loc.file, line=ov.loc.line, key=ov.text))
                continue
        elif schema_has(config, ov.path)[0]:
            sub = ov.path
        else:
            continue
        ok, why = schema_has(config, sub)
        if not ok:
            problems.append(InputError(why, file=ov.loc.file, line=ov.loc.line, key=".".join(ov.path)))
            continue
        _set(merged, sub, ov.value, ov.loc)
    return problems


def _set(merged: Located, path: tuple[str, ...], value: Any, loc: Loc) -> None:
    obj = merged.data
    real: list[Any] = []  # the key path as the data spells it (list indices are ints)
    for comp in path[:-1]:
        key: Any = int(comp) if isinstance(obj, list) and comp.isdigit() else comp
        real.append(key)
        if isinstance(obj, list):
            obj = obj[key]
            continue
        if not isinstance(obj.get(key), dict | list):
            obj[key] = {}
            merged.locs[tuple(real)] = loc
        obj = obj[key]
    last: Any = int(path[-1]) if isinstance(obj, list) and path[-1].isdigit() else path[-1]
    real.append(last)
    obj[last] = value
    target = tuple(real)
    for p in [p for p in merged.locs if p[: len(target)] == target]:
        del merged.locs[p]
    merged.locs[target] = loc
