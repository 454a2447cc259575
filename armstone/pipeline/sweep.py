"""Sweeps: one pipeline run per point of a grid of overrides, sharing one store.

The points' stages are deduplicated by key, so a stage every point shares (the task, the IRM, the
plan for one seed) runs once; the unique stage runs form one DAG that an executor works through
as inputs become ready. A sweep folder ``runs/sweeps/<name>/`` records each point's overrides,
state and metrics; re-running a sweep runs only what is not in the store.

A sweep file (``sweeps/*.yaml``)::

    pipeline: smoke
    set: ["simulate.layers=[0]"]           # applies to every point
    product:                               # every combination of these
      simulate.mpc.mode: [quadratic, barrier, hybrid]
      seed: "0:4"                          # a range: 0, 1, 2, 3 (a key without a stage: every
                                           # stage that has it, here tcpp and simulate)
    zip:                                   # these vary together (equal lengths)
      simulate.mpc.region_sigma: [10, 25]
      simulate.mpc.barrier_mu: [0.01, 0.005]
    plot:                                  # optional: metrics against an axis or a metric, a line
      x: simulate.mpc.region_sigma         # per value of `series` (default: bars per point group)
      series: simulate.mpc.mode
      metrics: [evaluate.ee_mean_mm]
"""

from __future__ import annotations

import hashlib
import itertools
import json
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml
from pydantic import BaseModel, ConfigDict, Field, ValidationError

from armstone.errors import InputError
from armstone.pipeline.errors import ConfigError
from armstone.pipeline.fsutil import write_json_atomic
from armstone.pipeline.keys import canonical_json
from armstone.pipeline.validation import validation_problems
from armstone.pipeline.yamlsrc import load_located

Values = list[Any] | str


class SweepPlot(BaseModel):
    model_config = ConfigDict(extra="forbid")
    x: str = Field(description="axis or metric (STAGE.METRIC) on the horizontal axis")
    series: str | None = Field(None, description="axis whose values each get a line")
    metrics: list[str] = Field(default_factory=list, description="metrics drawn, a panel each (default: those that vary)")


class SweepFile(BaseModel):
    model_config = ConfigDict(extra="forbid")
    name: str | None = Field(None, description="sweep name (default: the file's stem)")
    pipeline: str = Field(description="pipeline file or name")
    set: list[str] = Field(default_factory=list, description="overrides applied to every point")
    product: dict[str, Values] = Field(default_factory=dict, description="axes combined in full")
    zip: dict[str, Values] = Field(default_factory=dict, description="axes that vary together")
    plot: SweepPlot | None = Field(None, description="how plot.png draws the results")


def parse_values(spec: Values, where: str) -> list[Any]:
    """``[a, b]`` as is; ``"a,b,c"`` split and typed by YAML; ``"0:10"`` / ``"0:10:2"`` a range."""
    if isinstance(spec, list):
        return spec
    text = str(spec).strip()
    if ":" in text and all(p.strip().lstrip("-").isdigit() for p in text.split(":")):
        parts = [int(p) for p in text.split(":")]
        if len(parts) not in (2, 3):
            raise InputError(f"a range is START:STOP or START:STOP:STEP, got {text!r}", file=where)
        return list(range(*parts))
    return [yaml.safe_load(v) if v.strip() else "" for v in text.split(",")]


@dataclass
class Sweep:
    """A named set of points; each point is a list of ``--set`` overrides."""

    name: str
    pipeline: str
    base: list[str]
    axes: list[str]
    points: list[dict[str, Any]]
    plot: SweepPlot | None = None

    def overrides(self, i: int) -> list[str]:
        return [*self.base, *(f"{k}={_yaml_scalar(v)}" for k, v in self.points[i].items())]


def _yaml_scalar(v: Any) -> str:
    return yaml.safe_dump(v, default_flow_style=True).strip().removesuffix("...").strip()


def build_sweep(pipeline: str, product: dict[str, Values], zipped: dict[str, Values], base: list[str],
                name: str | None = None, where: str = "--axis") -> Sweep:
    prod = {k: parse_values(v, where) for k, v in product.items()}
    zips = {k: parse_values(v, where) for k, v in zipped.items()}
    lengths = {len(v) for v in zips.values()}
    if len(lengths) > 1:
        raise InputError(f"zipped axes need equal lengths, got {sorted(lengths)}", file=where)
    for k, v in {**prod, **zips}.items():
        if not v:
            raise InputError(f"axis {k!r} has no values", file=where)
    zip_rows = [dict(zip(zips, row)) for row in zip(*zips.values())] if zips else [{}]
    points = [dict(zip(prod, combo)) | z for combo in itertools.product(*prod.values()) for z in zip_rows]
    axes = [*prod, *zips]
    if name is None:
        digest = hashlib.sha256(canonical_json([pipeline, base, points]).encode()).hexdigest()[:8]
        name = f"{Path(pipeline).stem}-{digest}"
    return Sweep(name, pipeline, base, axes, points)


def load_sweep_file(path: Path) -> Sweep:
    located = load_located(path)
    try:
        sf = SweepFile.model_validate(located.data)
    except ValidationError as exc:
        raise ConfigError(validation_problems(exc, located, SweepFile)) from exc
    sweep = build_sweep(sf.pipeline, sf.product, sf.zip, sf.set, sf.name or path.stem, str(path))
    if sf.plot is not None and sf.plot.series is not None and sf.plot.series not in sweep.axes:
        raise InputError(f"plot.series {sf.plot.series!r} is not an axis of the sweep (axes: {', '.join(sweep.axes)})",
                         file=str(path), line=(located.loc(("plot", "series")) or located.loc(())).line)
    sweep.plot = sf.plot
    return sweep


@dataclass
class Task:
    """One unique stage run of the sweep (a key), with the point whose pipeline defines it."""

    key: str
    stage: str
    point: int
    deps: set[str]
    points: set[int] = field(default_factory=set)


@dataclass
class PointState:
    index: int
    values: dict[str, Any]
    keys: dict[str, str]
    state: str = "pending"  # pending | done | failed
    error: str = ""
    metrics: dict[str, dict[str, float]] = field(default_factory=dict)


class SweepFolder:
    """``runs/sweeps/<name>/``: the sweep's definition and one JSON file per point."""

    def __init__(self, runs_dir: Path, sweep: Sweep) -> None:
        self.dir = runs_dir / "sweeps" / sweep.name
        (self.dir / "points").mkdir(parents=True, exist_ok=True)
        write_json_atomic(self.dir / "sweep.json", {"name": sweep.name, "pipeline": sweep.pipeline, "set": sweep.base,
                                                    "axes": sweep.axes, "points": sweep.points})

    def write_point(self, p: PointState) -> None:
        write_json_atomic(self.dir / "points" / f"{p.index:04d}.json", {
            "index": p.index, "values": p.values, "state": p.state, "error": p.error, "keys": p.keys,
            "metrics": p.metrics})

    def read_points(self) -> list[dict[str, Any]]:
        return [json.loads(f.read_text()) for f in sorted((self.dir / "points").glob("*.json"))]


def plan_tasks(points: list[PointState], pipelines: list[Any]) -> dict[str, Task]:
    """Unique stage runs across all points, keyed by artifact key."""
    tasks: dict[str, Task] = {}
    for pt, p in zip(points, pipelines):
        for st in p.stages.values():
            key = pt.keys[st.name]
            deps = {pt.keys[u] for u in st.upstream()}
            t = tasks.setdefault(key, Task(key, st.name, pt.index, deps))
            t.points.add(pt.index)
    return tasks


def schedule(tasks: dict[str, Task], done: set[str], submit: Callable[[Task], Any],
             wait: Callable[[list[Any]], tuple[list[tuple[Any, BaseException | None]], list[Any]]],
             on_done: Callable[[Task, BaseException | None], None]) -> None:
    """Run every task whose dependencies are done, as they become ready, until none is left.

    ``submit(task) -> handle``; ``wait(handles) -> (finished [(handle, error or None)], still running)``.
    A failed task fails every task that depends on it (reported through ``on_done``).
    """
    failed: set[str] = set()
    running: dict[Any, Task] = {}
    pending = {k: t for k, t in tasks.items() if k not in done}
    while pending or running:
        for k, t in list(pending.items()):
            if t.deps & failed:
                failed.add(k)
                del pending[k]
                on_done(t, RuntimeError(f"an input of {t.stage} failed"))
            elif t.deps <= done:
                running[submit(t)] = t
                del pending[k]
        if not running:
            if pending:  # only unreachable tasks left
                for k, t in pending.items():
                    on_done(t, RuntimeError(f"inputs of {t.stage} never became ready"))
            break
        finished, _ = wait(list(running))
        for handle, err in finished:
            t = running.pop(handle)
            if err is None:
                done.add(t.key)
            else:
                failed.add(t.key)
            on_done(t, err)
