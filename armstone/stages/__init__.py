"""The registry: the name a pipeline file ``uses:`` -> the stage's definition.

Each stage is one module here exposing ``STAGE`` (an :class:`armstone.pipeline.stage.StageDef`).
Stage modules import their domain code inside ``run`` so that loading a stage stays cheap, and the
registry imports a stage's module only when a pipeline (or ``armstone stages``) asks for that stage.
Stage modules write their annotations as objects, not strings (no ``from __future__ import
annotations``): pydantic would compile and evaluate each string when the config class is built.
"""

from __future__ import annotations

import importlib
import os
from collections.abc import Iterator, Mapping
from functools import cache
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:  # the CLI imports this module to register ``sweep``; the stages load on first use
    from armstone.pipeline.stage import StageDef

#: Registered stage name -> module defining it, in pipeline order.
STAGE_MODULES: dict[str, str] = {
    "slice": "armstone.stages.slice",
    "robot": "armstone.stages.robot",
    "irm": "armstone.stages.irm",
    "tcpp": "armstone.stages.tcpp",
    "smooth": "armstone.stages.smooth",
    "regions": "armstone.stages.regions",
    "simulate": "armstone.stages.simulate",
    "evaluate": "armstone.stages.evaluate",
    "export": "armstone.stages.export",
    "report": "armstone.stages.report",
}


def registry() -> StageRegistry:
    """Every registered stage by name, plus those of the modules named in ``$ARMSTONE_PLUGINS``.

    A plugin module (comma-separated module names in the variable) exposes ``STAGES``, a list of
    :class:`StageDef`, or a single ``STAGE``. The registry is a read-only mapping whose names are
    known at once; a stage's module is imported when its definition is first asked for, so a
    pipeline loads the configs of the stages it names and no others.
    """
    return _registry(os.environ.get("ARMSTONE_PLUGINS", ""))


class StageRegistry(Mapping[str, "StageDef"]):
    """Stage name -> :class:`StageDef`, importing a registered stage's module on first use.

    ``name in reg``, ``len`` and iterating the names import nothing; ``reg[name]`` and ``reg.get``
    import that one stage's module (and check that it registers ``name``); ``values()`` and
    ``items()`` import them all. Plugin stages are loaded with the registry (their module is
    what names them).
    """

    def __init__(self, modules: Mapping[str, str], plugins: Mapping[str, StageDef]) -> None:
        self._modules = dict(modules)
        self._loaded: dict[str, StageDef] = dict(plugins)
        self._names = [*self._modules, *(n for n in plugins if n not in self._modules)]

    def __getitem__(self, name: str) -> StageDef:
        stage = self._loaded.get(name)
        if stage is None:
            module = self._modules[name]  # KeyError for an unknown name, as a dict
            stage = importlib.import_module(module).STAGE
            if stage.name != name:
                raise RuntimeError(f"{module} registers {stage.name!r}, expected {name!r}")
            self._loaded[name] = stage
        return stage

    def __contains__(self, name: object) -> bool:
        return name in self._modules or name in self._loaded

    def __iter__(self) -> Iterator[str]:
        return iter(self._names)

    def __len__(self) -> int:
        return len(self._names)

    def __repr__(self) -> str:
        return f"StageRegistry({self._names})"

    def __reduce__(self) -> tuple[Any, ...]:
        # a sweep hands the registry to its workers: they rebuild it and load what they use
        return (StageRegistry, (self._modules, {n: s for n, s in self._loaded.items() if n not in self._modules}))


@cache
def _registry(plugins: str) -> StageRegistry:
    extra: dict[str, StageDef] = {}
    for module in filter(None, (m.strip() for m in plugins.split(","))):
        mod = importlib.import_module(module)
        for stage in getattr(mod, "STAGES", None) or [mod.STAGE]:
            if stage.name in STAGE_MODULES or stage.name in extra:
                raise RuntimeError(f"plugin {module} registers {stage.name!r}, which already exists")
            extra[stage.name] = stage
    return StageRegistry(STAGE_MODULES, extra)
