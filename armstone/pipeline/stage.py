"""What a stage is, as the engine sees it: a config model, named inputs, a run function.

A stage module in :mod:`armstone.stages` defines a :class:`StageConfig` subclass and a ``run``
function, and exposes them as a :class:`StageDef`::

    class SliceConfig(StageConfig):
        spacing_m: Metres = Field(0.0025, description="resampling step along the path (paper Sec. VI)")

    def run(ctx: StageContext) -> dict[str, float]:
        from armstone.task import build_task          # domain code, imported lazily
        task = build_task(ctx.config.model_dump())
        ctx.out.save_npz("task.npz", **task.to_arrays())
        return {"total_length_m": task.length_m}

    STAGE = StageDef(name="slice", version="1", config=SliceConfig, run=run, doc=__doc__)

The engine gives ``run`` a :class:`StageContext`: the validated config, read handles to the input
artifacts, a writer into a staging directory that becomes the output artifact atomically, per-unit
checkpoints for long stages, progress, a logger and a process-pool ``map``.
"""

from __future__ import annotations

import logging
from collections.abc import Callable, Iterable, Iterator, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any, Generic, TypeVar

from pydantic import BaseModel, ConfigDict

if TYPE_CHECKING:
    from armstone.pipeline.artifact import Artifact, ArtifactWriter, Units
    from armstone.pipeline.memo import Memo
    from armstone.pipeline.progress import Progress


class StageConfig(BaseModel):
    """Base of every stage config: unknown keys are errors, values are validated on assignment,
    and a number must be finite (no ``.inf`` or ``.nan``, no ``1e400``)."""

    model_config = ConfigDict(extra="forbid", validate_assignment=True, allow_inf_nan=False)


C = TypeVar("C", bound=StageConfig)


@dataclass(frozen=True)
class InputSpec:
    """One named input of a stage.

    Parameters
    ----------
    kind : str
        The registered stage whose artifact this input expects (``"slice"``, ``"irm"``...).
        ``"*"`` accepts any stage.
    many : bool
        The pipeline names a list of stages here (the report reads every evaluation).
    optional : bool
        The pipeline may leave this input out.
    doc : str
        One line for ``armstone stages``.
    """

    kind: str
    many: bool = False
    optional: bool = False
    doc: str = ""


@dataclass(frozen=True)
class StageDef(Generic[C]):
    """A registered stage.

    ``version`` is part of every artifact key: bump it when the stage's output changes for the
    same config and inputs, so stale artifacts are recomputed rather than trusted.
    """

    name: str
    version: str
    config: type[C]
    run: Callable[[StageContext[C]], Mapping[str, float] | None]
    inputs: Mapping[str, InputSpec] = field(default_factory=dict)
    doc: str = ""


MapFn = Callable[[Callable[[Any], Any], Iterable[Any]], Iterator[Any]]


@dataclass
class StageContext(Generic[C]):
    """Everything a running stage may touch. Built by the runner; stages never build one.

    Attributes
    ----------
    name : str
        The stage's name in the pipeline file (``plan``), not its kind (``tcpp``).
    config : StageConfig
        The validated, fully resolved config.
    inputs : dict
        Input name -> :class:`~armstone.pipeline.artifact.Artifact` (or a list of them when the
        input is ``many``); missing optional inputs are absent.
    out : ArtifactWriter
        Writes files into the output artifact's staging directory.
    units : Units
        Per-unit checkpoints (a layer, a batch): a resumed stage finds the units it finished.
    progress : Progress
        ``with ctx.progress.task("layers", total=5, unit="layer") as bar: bar.advance()``.
    log : logging.Logger
        Goes to the console and to the run's log file.
    map : callable
        ``map(fn, items) -> iterator`` over the run's executor (a process pool by default): every
        item is submitted at once, results come in item order as they finish. ``fn`` and the
        items must pickle.
    workers : int
        How many workers ``map`` uses.
    diagnostics : Path
        A folder (made on first use by the stage) for what a failing stage wants the user to see,
        such as a picture of where planning got stuck; it is in the run folder, since the store
        keeps nothing of a failed stage.
    timings : dict
        Where the stage puts its wall-clock figures (``layer0.planning_time_s``), apart from the
        metrics it returns: they differ from run to run, so they are no result. The run's
        metrics show both; the artifact's manifest keeps them under ``timings``, and none of its
        data files may hold them (a wall-clock file is named ``timings*``, see
        :func:`armstone.pipeline.artifact.is_timing_file`). A resumed stage adds those of the
        units it reused (``Unit.timings``).
    """

    name: str
    config: C
    inputs: dict[str, Artifact | list[Artifact]]
    out: ArtifactWriter
    units: Units
    progress: Progress
    log: logging.Logger
    map: MapFn
    workers: int = 1
    diagnostics: Path = field(default_factory=lambda: Path("diagnostics"))
    timings: dict[str, float] = field(default_factory=dict)
    memo: Memo | None = None

    def input(self, name: str) -> Artifact:
        """The single artifact wired to input ``name``."""
        art = self.inputs[name]
        if isinstance(art, list):
            raise TypeError(f"input {name!r} is a list; use ctx.inputs[{name!r}]")
        return art

    def input_list(self, name: str) -> Sequence[Artifact]:
        """The artifacts wired to a ``many`` input (empty when an optional one is absent)."""
        art = self.inputs.get(name, [])
        return art if isinstance(art, list) else [art]
