"""Pipeline YAML -> validated, fully resolved stages; every problem located as FILE:LINE.

A pipeline file::

    name: bowtie                       # optional, defaults to the file's stem
    description: the paper's bowtie, hybrid mode
    stages:
      task:
        uses: slice                    # a registered stage (`armstone stages`)
        config: tasks/bowtie.yaml      # a file, an inline mapping, or a list of both
      plan:
        uses: tcpp
        inputs: {task: task, irm: irm} # input name -> stage name (a list for many-inputs)
        config:
          - configs/tcpp/default.yaml  # merged in order, later wins
          - {include: configs/tcpp/fast.yaml, at: rrt}   # a file placed under a key
          - {seed: 3}                  # inline keys
        require: ["layer*.success == 1"]   # judged after the run (armstone.pipeline.requirements)

A path is looked up relative to the file that names it, then to the project root (the folder
holding ``pipelines/``), then in the starter project armstone ships (:mod:`armstone.pipeline.project`),
so a pipeline copied into one's own folder still finds armstone's configs and tasks.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from pydantic import BaseModel, ConfigDict, ValidationError

from armstone.errors import InputError
from armstone.pipeline.errors import ConfigError
from armstone.pipeline.files import file_fields
from armstone.pipeline.fsutil import sha256_file
from armstone.pipeline.overrides import Override, apply_overrides
from armstone.pipeline.requirements import Requirement
from armstone.pipeline.schema import schema_has, suggest
from armstone.pipeline.stage import StageConfig, StageDef
from armstone.pipeline.validation import nonfinite_problems, validation_problems
from armstone.pipeline.yamlout import safe_dump
from armstone.pipeline.yamlsrc import Loc, Located, load_located, merge_into

_NAME = re.compile(r"^[A-Za-z][A-Za-z0-9_-]*$")


class _StageEntry(BaseModel):
    model_config = ConfigDict(extra="forbid")
    uses: str
    config: str | dict[str, Any] | list[str | dict[str, Any]] = []
    inputs: dict[str, str | list[str]] = {}
    description: str = ""
    require: list[str] = []


class _PipelineFile(BaseModel):
    model_config = ConfigDict(extra="forbid")
    name: str | None = None
    description: str = ""
    stages: dict[str, _StageEntry]


@dataclass
class ResolvedStage:
    """One stage of a pipeline with its config validated and its inputs wired.

    ``config`` is what the stage runs with (input files as absolute paths); ``config_json`` is the
    canonical form that goes into the key and the manifest (input files relative to the project
    root), and ``files`` maps each input file so named to its sha256.
    """

    name: str
    kind: str
    stage: StageDef
    config: StageConfig
    config_json: dict[str, Any]
    files: dict[str, str]
    inputs: dict[str, str | list[str]]
    loc: Loc
    description: str = ""
    require: list[Requirement] = field(default_factory=list)

    def upstream(self) -> list[str]:
        """Names of the stages this one reads, in input order."""
        out: list[str] = []
        for v in self.inputs.values():
            out.extend(v if isinstance(v, list) else [v])
        return out


@dataclass
class Pipeline:
    """A validated pipeline: stages in dependency order."""

    name: str
    path: Path
    root: Path
    description: str
    stages: dict[str, ResolvedStage]
    overrides: list[str] = field(default_factory=list)

    def upstream_closure(self, name: str) -> list[str]:
        """``name`` and everything it reads, in dependency order."""
        need = {name}
        for st in reversed(list(self.stages.values())):
            if st.name in need:
                need.update(st.upstream())
        return [n for n in self.stages if n in need]


def find_pipeline(arg: str, cwd: Path | None = None) -> Path:
    """A pipeline by path, or by name in ``./pipelines/`` or in armstone's own ``pipelines/``."""
    from armstone.pipeline.project import bundled_project

    cwd = cwd or Path.cwd()
    direct = Path(arg)
    if direct.is_file():
        return direct
    names = [arg] if arg.endswith((".yaml", ".yml")) else [f"{arg}.yaml", f"{arg}.yml"]
    project = bundled_project()
    bundled = (project / "pipelines") if project else cwd / "pipelines"
    for folder in (cwd / "pipelines", bundled):
        for n in names:
            if (folder / n).is_file():
                return folder / n
    known = sorted({p.name for d in (cwd / "pipelines", bundled) if d.is_dir() for p in d.glob("*.yaml")})
    hint = f"; known pipelines: {', '.join(known)}" if known else ""
    raise InputError(f"no pipeline file {arg!r} here or in pipelines/{hint}", file=arg)


def _shown(path: Path) -> str:
    try:
        return str(path.resolve().relative_to(Path.cwd().resolve()))
    except ValueError:
        return str(path.resolve())


def _key_path(target: Path, root: Path) -> str:
    """How a named file appears in the key: relative to the project root, or to armstone's starter
    project (``armstone:tasks/...``, the same wherever armstone is installed), or absolute."""
    from armstone.pipeline.project import bundled_project

    try:
        return target.relative_to(root).as_posix()
    except ValueError:
        pass
    bundled = bundled_project()
    if bundled is not None:
        try:
            return "armstone:" + target.relative_to(bundled).as_posix()
        except ValueError:
            pass
    return str(target)


class _Resolver:
    def __init__(self, path: Path, registry: dict[str, StageDef]) -> None:
        self.path = path.resolve()
        self.shown = _shown(path)
        self.registry = registry
        folder = self.path.parent
        self.root = folder.parent if folder.name == "pipelines" else folder
        self.problems: list[InputError] = []
        self.sources: dict[str, Path] = {self.shown: self.path}

    def err(self, loc: Loc | None, key: str | None, message: str) -> None:
        loc = loc or Loc(self.shown)
        self.problems.append(InputError(message, file=loc.file, line=loc.line, key=key))

    def _config_file(self, ref: str, loc: Loc | None, key: str) -> Path | None:
        from armstone.pipeline.project import find_file

        found = find_file(ref, [self.path.parent, self.root])
        if found is None:
            self.err(loc, key, f"config file {ref!r} not found (looked beside {self.shown}, in "
                     f"{_shown(self.root) or '.'} and in armstone's starter project)")
        return found

    def _load_config(self, ref: str, loc: Loc | None, key: str) -> Located | None:
        path = self._config_file(ref, loc, key)
        if path is None:
            return None
        shown = _shown(path)
        self.sources[shown] = path
        try:
            located = load_located(path, shown)
        except InputError as exc:
            self.problems.append(exc)
            return None
        if not isinstance(located.data, dict):
            self.err(Loc(shown, 1), None, "a config file must hold a mapping of keys")
            return None
        return located

    def merged_config(self, name: str, entry: _StageEntry, doc: Located) -> Located:
        items = entry.config if isinstance(entry.config, list) else [entry.config]
        base_path: tuple[Any, ...] = ("stages", name, "config")
        merged = Located({}, {(): doc.loc(base_path) or Loc(self.shown)})
        for i, item in enumerate(items):
            item_path = base_path if not isinstance(entry.config, list) else (*base_path, i)
            item_loc = doc.loc(item_path)
            key = f"{name}.config" + (f"[{i}]" if isinstance(entry.config, list) else "")
            if isinstance(item, str):
                part = self._load_config(item, item_loc, key)
                if part is not None:
                    merge_into(merged, part)
            elif isinstance(item, dict) and "include" in item:
                extra = set(item) - {"include", "at"}
                if extra or not isinstance(item["include"], str):
                    self.err(item_loc, key, "an include item is {include: FILE, at: KEY.PATH}; "
                             f"unexpected {sorted(extra) or 'include value'}")
                    continue
                part = self._load_config(item["include"], item_loc, key)
                at = tuple(str(item.get("at", "")).split(".")) if item.get("at") else ()
                if part is not None:
                    merge_into(merged, part, at)
            elif isinstance(item, dict):
                inline = Located(item, {p[len(item_path):]: loc for p, loc in doc.locs.items()
                                        if p[: len(item_path)] == item_path})
                merge_into(merged, inline)
        return merged

    def resolve_stage(self, name: str, entry: _StageEntry, doc: Located, overrides: list[Override]) -> ResolvedStage | None:
        loc = doc.loc(("stages", name))
        if not _NAME.match(name):
            self.err(loc, name, "stage names start with a letter and hold letters, digits, '-' and '_'")
        stage = self.registry.get(entry.uses)
        if stage is None:
            self.err(doc.loc(("stages", name, "uses")), f"{name}.uses",
                     f"unknown stage {entry.uses!r}{suggest(entry.uses, set(self.registry))} "
                     "(`armstone stages` lists them)")
            return None
        merged = self.merged_config(name, entry, doc)
        self.problems.extend(apply_overrides(merged, overrides, name, stage.config))
        try:
            model = stage.config.model_validate(merged.data)
        except ValidationError as exc:
            self.problems.extend(validation_problems(exc, merged, stage.config, prefix=name))
            return None
        nonfinite = nonfinite_problems(model, merged, prefix=name)
        if nonfinite:
            self.problems.extend(nonfinite)
            return None
        config_json, files = self._files(name, model, merged)
        if config_json is None:
            return None
        require = []
        for i, text in enumerate(entry.require):
            try:
                require.append(Requirement.parse(name, text, doc.loc(("stages", name, "require", i)) or Loc(self.shown)))
            except InputError as exc:
                self.problems.append(exc)
        return ResolvedStage(name, entry.uses, stage, model, config_json, files, dict(entry.inputs), loc or Loc(self.shown),
                             entry.description, require)

    def _files(self, name: str, model: StageConfig, merged: Located) -> tuple[dict[str, Any] | None, dict[str, str]]:
        from armstone.pipeline.project import find_file

        config_json = model.model_dump(mode="json")
        files: dict[str, str] = {}
        ok = True
        for key_path, value in list(file_fields(model)):
            loc = merged.loc(key_path)
            base = self.sources.get(loc.file).parent if loc and loc.file in self.sources else Path.cwd()
            found = find_file(value, [base, self.root])
            if found is None:
                self.err(loc, ".".join(map(str, (name, *key_path))),
                         f"file {value!r} not found (looked at {_shown((base / value).resolve())}, in the project "
                         "root and in armstone's starter project)")
                ok = False
                continue
            target = found
            rel = _key_path(target, self.root)
            files[rel] = sha256_file(target)
            _set_model_path(model, key_path, str(target))
            _set_json_path(config_json, key_path, rel)
        return (config_json if ok else None), files

    def check_inputs(self, entries: dict[str, _StageEntry], doc: Located) -> dict[str, dict[str, str | list[str]]]:
        """Check every stage's inputs against its kind's specs; return them normalised."""
        wired: dict[str, dict[str, str | list[str]]] = {}
        for name, entry in entries.items():
            stage = self.registry.get(entry.uses)
            if stage is None:
                continue
            specs = stage.inputs
            wired[name] = dict(entry.inputs)
            for slot, ref in entry.inputs.items():
                loc = doc.loc(("stages", name, "inputs", slot))
                key = f"{name}.inputs.{slot}"
                spec = specs.get(slot)
                if spec is None:
                    known = ", ".join(specs) or "none"
                    self.err(loc, key, f"stage {entry.uses!r} has no input {slot!r}{suggest(slot, set(specs))} "
                             f"(its inputs: {known})")
                    continue
                refs = ref if isinstance(ref, list) else [ref]
                if isinstance(ref, list) and not spec.many:
                    self.err(loc, key, f"input {slot!r} takes one stage, not a list")
                for r in refs:
                    up = entries.get(r)
                    if up is None:
                        self.err(loc, key, f"no stage named {r!r} in this pipeline{suggest(r, set(entries))}")
                    elif r == name:
                        self.err(loc, key, "a stage cannot read its own output")
                    elif spec.kind != "*" and up.uses != spec.kind:
                        self.err(loc, key, f"input {slot!r} wants a {spec.kind!r} stage, {r!r} is a {up.uses!r} stage")
                if spec.many and not isinstance(ref, list):
                    wired[name][slot] = [ref]
            for slot, spec in specs.items():
                if slot not in entry.inputs and not spec.optional:
                    self.err(doc.loc(("stages", name)), f"{name}.inputs",
                             f"missing input {slot!r} (a {spec.kind!r} stage); add `inputs: {{{slot}: STAGE}}`")
        return wired

    def order(self, entries: dict[str, _StageEntry], doc: Located) -> list[str]:
        """Stage names in dependency order (file order among equals); cycles are problems."""
        ups = {n: [r for ref in e.inputs.values() for r in (ref if isinstance(ref, list) else [ref])
                   if r in entries and r != n] for n, e in entries.items()}
        done: list[str] = []
        pending = list(entries)
        while pending:
            ready = [n for n in pending if all(u in done for u in ups[n])]
            if not ready:
                cycle = ", ".join(pending)
                for n in pending:
                    self.err(doc.loc(("stages", n, "inputs")) or doc.loc(("stages", n)), f"{n}.inputs",
                             f"inputs form a cycle among stages {cycle}")
                return done
            done.extend(ready)
            pending = [n for n in pending if n not in ready]
        return done


def load_pipeline(path: Path, registry: dict[str, StageDef], overrides: list[str] | None = None) -> Pipeline:
    """Read, validate and resolve a pipeline file; raise :class:`ConfigError` listing every problem."""
    res = _Resolver(path, registry)
    try:
        doc = load_located(res.path, res.shown)
    except InputError as exc:
        raise ConfigError([exc]) from exc
    try:
        pf = _PipelineFile.model_validate(doc.data)
    except ValidationError as exc:
        raise ConfigError(validation_problems(exc, doc, _PipelineFile)) from exc
    if not pf.stages:
        raise ConfigError([InputError("a pipeline needs at least one stage under `stages:`", file=res.shown,
                                      line=(doc.loc(("stages",)) or Loc(res.shown)).line)])
    parsed, problems = Override.parse_all(overrides or [])
    res.problems.extend(problems)
    _check_override_targets(parsed, pf, registry, res)
    wired = res.check_inputs(pf.stages, doc)
    order = res.order(pf.stages, doc)
    stages: dict[str, ResolvedStage] = {}
    for name in order:
        st = res.resolve_stage(name, pf.stages[name], doc, parsed)
        if st is not None:
            st.inputs = wired.get(name, st.inputs)
            stages[name] = st
    if res.problems:
        raise ConfigError(sorted(res.problems, key=lambda e: (e.file != res.shown, e.file or "", e.line or 0)))
    return Pipeline(pf.name or res.path.stem, res.path, res.root, pf.description, stages, list(overrides or []))


def _check_override_targets(parsed: list[Override], pf: _PipelineFile, registry: dict[str, StageDef], res: _Resolver) -> None:
    """An override must name a stage of this pipeline, or a key that some stage's schema has."""
    for ov in parsed:
        head = ov.path[0]
        if head in pf.stages:
            continue
        if any(schema_has(registry[e.uses].config, ov.path)[0] for e in pf.stages.values() if e.uses in registry):
            continue
        res.err(ov.loc, ".".join(ov.path), f"names no stage of this pipeline and no key of any stage{suggest(head, set(pf.stages))}")


def _set_model_path(model: BaseModel, path: tuple[Any, ...], value: Any) -> None:
    obj: Any = model
    for k in path[:-1]:
        obj = obj[k] if isinstance(obj, list | dict) else getattr(obj, k)
    setattr(obj, path[-1], value)


def _set_json_path(data: dict[str, Any], path: tuple[Any, ...], value: Any) -> None:
    obj: Any = data
    for k in path[:-1]:
        obj = obj[k]
    obj[path[-1]] = value


def dump_resolved(p: Pipeline, keys: dict[str, str] | None = None) -> str:
    """The resolved pipeline as YAML: what a run used, for the run folder and `pipeline show`."""
    body = {
        "name": p.name,
        "file": str(p.path),
        "overrides": p.overrides,
        "stages": {
            st.name: {
                "uses": st.kind,
                "version": st.stage.version,
                **({"key": keys[st.name]} if keys and st.name in keys else {}),
                "inputs": st.inputs,
                "config": st.config_json,
                **({"files": st.files} if st.files else {}),
            }
            for st in p.stages.values()
        },
    }
    return safe_dump(body)  # yaml.safe_dump's text (armstone.pipeline.yamlout)
