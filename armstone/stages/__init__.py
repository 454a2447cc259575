"""The registry: the name a pipeline file ``uses:`` -> the stage's definition.

Each stage is one module here exposing ``STAGE`` (an :class:`armstone.pipeline.stage.StageDef`).
Stage modules import their domain code inside ``run`` so that loading the registry stays cheap.
"""

from __future__ import annotations

import importlib
import os
from functools import cache
from typing import TYPE_CHECKING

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


def registry() -> dict[str, StageDef]:
    """Every registered stage by name, plus those of the modules named in ``$ARMSTONE_PLUGINS``.

    A plugin module (comma-separated module names in the variable) exposes ``STAGES``, a list of
    :class:`StageDef`, or a single ``STAGE``.
    """
    return _registry(os.environ.get("ARMSTONE_PLUGINS", ""))


@cache
def _registry(plugins: str) -> dict[str, StageDef]:
    stages: dict[str, StageDef] = {}
    for name, module in STAGE_MODULES.items():
        stage = importlib.import_module(module).STAGE
        if stage.name != name:
            raise RuntimeError(f"{module} registers {stage.name!r}, expected {name!r}")
        stages[name] = stage
    for module in filter(None, (m.strip() for m in plugins.split(","))):
        mod = importlib.import_module(module)
        for stage in getattr(mod, "STAGES", None) or [mod.STAGE]:
            if stage.name in stages:
                raise RuntimeError(f"plugin {module} registers {stage.name!r}, which already exists")
            stages[stage.name] = stage
    return stages
