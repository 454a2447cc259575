"""YAML that remembers where every key came from.

``load_located(path)`` returns plain Python data (dicts, lists, scalars; ``yaml.safe_load``
semantics) and a map from key path to :class:`Loc`, so any later complaint about a value can name
the file and line that set it. Merging keeps the location of the value that won.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml

from armstone.errors import InputError

KeyPath = tuple[Any, ...]


@dataclass(frozen=True)
class Loc:
    """A place in a source: a file (or ``--set``) and a 1-based line."""

    file: str
    line: int | None = None


@dataclass
class Located:
    """Data plus the location of every key path in it (the empty path is the document)."""

    data: Any
    locs: dict[KeyPath, Loc] = field(default_factory=dict)

    def loc(self, path: KeyPath) -> Loc | None:
        """Location of ``path`` or of its nearest located ancestor."""
        for n in range(len(path), -1, -1):
            hit = self.locs.get(tuple(path[:n]))
            if hit is not None:
                return hit
        return None


_PLAIN_TAGS = ("tag:yaml.org,2002:map", "tag:yaml.org,2002:seq")


class _Constructor(yaml.SafeLoader):
    """A SafeLoader used only to construct scalar nodes."""


def _construct(node: yaml.Node, file: str, path: KeyPath, locs: dict[KeyPath, Loc], scalars: _Constructor) -> Any:
    locs[path] = Loc(file, node.start_mark.line + 1)
    if isinstance(node, yaml.MappingNode | yaml.SequenceNode) and node.tag not in _PLAIN_TAGS:
        raise InputError(f"YAML tag {node.tag!r} is not allowed; write plain mappings, lists and scalars",
                         file=file, line=node.start_mark.line + 1)
    if isinstance(node, yaml.MappingNode):
        out: dict[Any, Any] = {}
        for key_node, value_node in node.value:
            if not isinstance(key_node, yaml.ScalarNode):
                raise InputError("mapping keys must be plain scalars", file=file, line=key_node.start_mark.line + 1)
            if key_node.tag == "tag:yaml.org,2002:merge":
                raise InputError("YAML merge keys ('<<') are not supported; write the keys out", file=file,
                                 line=key_node.start_mark.line + 1)
            key = scalars.construct_object(key_node)
            if key in out:
                raise InputError(f"duplicate key {key!r}", file=file, line=key_node.start_mark.line + 1)
            sub = (*path, key)
            out[key] = _construct(value_node, file, sub, locs, scalars)
            locs[sub] = Loc(file, key_node.start_mark.line + 1)
        return out
    if isinstance(node, yaml.SequenceNode):
        return [_construct(v, file, (*path, i), locs, scalars) for i, v in enumerate(node.value)]
    return scalars.construct_object(node)


#: libyaml's parser when PyYAML has it (same nodes and marks; composing the smoke pipeline's 11
#: files takes 0.03 s instead of 0.2 s of a warm no-op), else the pure-Python one.
_LOADER = getattr(yaml, "CSafeLoader", yaml.SafeLoader)


def parse_located(text: str, file: str) -> Located:
    """Parse YAML text; syntax errors become :class:`InputError` with the line."""
    try:
        node = yaml.compose(text, Loader=_LOADER)
    except yaml.MarkedYAMLError as exc:
        mark = exc.problem_mark or exc.context_mark
        line = None if mark is None else mark.line + 1
        text = f"YAML syntax: {exc.problem or exc.context}"
        if exc.context_mark is not None and exc.problem_mark is not None and exc.context_mark.line != exc.problem_mark.line:
            text += f" ({exc.context} at line {exc.context_mark.line + 1})"
        raise InputError(text, file=file, line=line) from exc
    except yaml.YAMLError as exc:
        raise InputError(f"YAML syntax: {exc}", file=file) from exc
    locs: dict[KeyPath, Loc] = {}
    if node is None:
        return Located({}, {(): Loc(file, 1)})
    try:
        # one constructor for the document's scalars: making a loader (its reader, scanner,
        # parser, resolver) for each of them cost a warm smoke no-op 10 M instructions (cachegrind)
        data = _construct(node, file, (), locs, _Constructor(""))
    except yaml.constructor.ConstructorError as exc:
        mark = exc.problem_mark
        raise InputError(f"YAML: {exc.problem}", file=file, line=None if mark is None else mark.line + 1) from exc
    return Located(data, locs)


def load_located(path: Path, shown_as: str | None = None) -> Located:
    """Read and parse a YAML file; ``shown_as`` is how messages name it (a relative path)."""
    name = shown_as or str(path)
    try:
        text = path.read_text()
    except FileNotFoundError as exc:
        raise InputError("file not found", file=name) from exc
    except OSError as exc:
        raise InputError(f"cannot read: {exc.strerror}", file=name) from exc
    return parse_located(text, name)


def merge_into(base: Located, top: Located, at: KeyPath = ()) -> None:
    """Deep-merge ``top`` into ``base`` at key path ``at``: mappings merge, anything else replaces.

    Locations follow the values: a replaced subtree drops the old locations under it.
    """
    if at:
        parent = base.data
        for i, k in enumerate(at[:-1]):
            if not isinstance(parent.get(k), dict):
                parent[k] = {}
                base.locs.setdefault(at[: i + 1], top.loc(()) or Loc("?"))
            parent = parent[k]
        last = at[-1]
        shifted = Located(top.data, {(*at, *p): loc for p, loc in top.locs.items()})
        if isinstance(parent.get(last), dict) and isinstance(top.data, dict):
            _merge_dict(parent[last], top.data, base.locs, shifted.locs, at)
        else:
            _drop_under(base.locs, at)
            parent[last] = top.data
            base.locs.update(shifted.locs)
        return
    if not isinstance(base.data, dict) or not isinstance(top.data, dict):
        base.data = top.data
        base.locs = dict(top.locs)
        return
    _merge_dict(base.data, top.data, base.locs, top.locs, ())


def _merge_dict(dst: dict, src: dict, dst_locs: dict, src_locs: dict, path: KeyPath) -> None:
    for k, v in src.items():
        sub = (*path, k)
        if isinstance(v, dict) and isinstance(dst.get(k), dict):
            _merge_dict(dst[k], v, dst_locs, src_locs, sub)
            if sub in src_locs:
                dst_locs[sub] = src_locs[sub]
        else:
            _drop_under(dst_locs, sub)
            dst[k] = v
            dst_locs.update({p: loc for p, loc in src_locs.items() if p[: len(sub)] == sub})


def _drop_under(locs: dict[KeyPath, Loc], path: KeyPath) -> None:
    for p in [p for p in locs if p[: len(path)] == path]:
        del locs[p]
