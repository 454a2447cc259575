"""Run one stage outside a pipeline file, for the stage's own tests.

``run_stage(STAGE, {"seed": 0}, {"task": task_artifact}, tmp_path)`` validates the config, runs the
stage through the real store (staging, checksums, atomic commit, units) and returns the artifact.
The same config and inputs return the cached artifact.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from armstone.pipeline.artifact import Artifact
from armstone.pipeline.executor import LocalExecutor
from armstone.pipeline.keys import key_material, stage_key
from armstone.pipeline.progress import Reporter
from armstone.pipeline.runner import Decision, Runner
from armstone.pipeline.spec import Pipeline, ResolvedStage
from armstone.pipeline.stage import StageDef
from armstone.pipeline.store import Store
from armstone.pipeline.yamlsrc import Loc


def run_stage(stage: StageDef, config: dict[str, Any], inputs: dict[str, Artifact | list[Artifact]],
              tmp_path: Path, *, name: str | None = None, store: Store | None = None, workers: int = 1,
              force: bool = False, quiet: bool = True) -> Artifact:
    """Run ``stage`` with ``config`` on ``inputs``; the store defaults to ``tmp_path / "store"``."""
    store = store or Store(Path(tmp_path) / "store")
    model = stage.config.model_validate(config)
    config_json = model.model_dump(mode="json")
    input_keys = {slot: ([a.key for a in art] if isinstance(art, list) else art.key) for slot, art in sorted(inputs.items())}
    material = key_material(stage.name, stage.version, config_json, input_keys, {})
    key = stage_key(material)
    name = name or stage.name
    rs = ResolvedStage(name, stage.name, stage, model, config_json, {}, {}, Loc("<test>"))
    pipeline = Pipeline("test", Path(tmp_path), Path(tmp_path), "", {name: rs})
    reporter = Reporter(quiet=quiet, plain=True)
    executor = LocalExecutor(workers)
    try:
        runner = Runner(store, reporter, executor)
        action = "run" if force or not store.has(key) else "cached"
        decision = Decision(name, stage.name, key, "missing", "forced" if force else "new", action)
        return runner.run_decided(pipeline, rs, decision, material, inputs)
    finally:
        executor.close()
