"""A small demo stage pair (and two helpers) that the engine tests run through real pipelines.

Loaded by the CLI through ``ARMSTONE_PLUGINS=demo_stages`` with this folder on PYTHONPATH.
"""

from __future__ import annotations

import os
import signal
import time
from pathlib import Path

import numpy as np
from pydantic import Field

from armstone.pipeline.files import InputFile
from armstone.pipeline.stage import InputSpec, StageConfig, StageContext, StageDef
from armstone.pipeline.units import Metres, Seconds


class SourceConfig(StageConfig):
    """Draws seeded numbers, one checkpointed unit at a time."""

    n: int = Field(5, ge=1, description="numbers per unit")
    units: int = Field(3, ge=1, description="units of work")
    seed: int = Field(0, description="seed of the generator")
    offset_m: Metres = Field(0.0, description="added to every number")
    unit_delay_s: Seconds = Field(0.0, ge=0, description="sleep per unit (its file written, not committed), so tests can kill mid-stage")
    map_delay_s: Seconds = Field(0.0, ge=0, description="sleep in each ctx.map item, so tests can kill while pool workers are busy")
    blob_bytes: int = Field(0, ge=0, description="a file of this many bytes in each unit after the first, so tests can fill a disk")
    data_file: InputFile | None = Field(None, description="a file whose bytes are summed in")
    die_once: str = Field("", description="marker path: the first run that finds it absent SIGKILLs itself mid-stage")


def _square(item: tuple[float, float]) -> float:
    x, delay_s = item
    time.sleep(delay_s)
    return x * x


def source_run(ctx: StageContext[SourceConfig]) -> dict[str, float]:
    cfg = ctx.config
    xs, walls = [], []
    with ctx.progress.task("units", total=cfg.units, unit="unit") as bar:
        for i in range(cfg.units):
            unit = ctx.units[f"u{i}"]
            if not unit.done:
                rng = np.random.default_rng([cfg.seed, i])
                x = rng.normal(size=cfg.n) + cfg.offset_m
                unit.save_npz("x.npz", x=x)
                if cfg.blob_bytes and i > 0:
                    unit.save_bytes("blob.bin", bytes(cfg.blob_bytes))
                t0 = time.perf_counter()
                time.sleep(cfg.unit_delay_s)
                unit.commit(metrics={"mean": float(x.mean())}, timings={"wall_s": time.perf_counter() - t0})
                if cfg.die_once and i == 0 and not Path(cfg.die_once).exists():
                    Path(cfg.die_once).write_text("died")
                    os.kill(os.getpid(), signal.SIGKILL)
            xs.append(unit.load_npz("x.npz")["x"])
            walls.append(unit.timings.get("wall_s", float("nan")))
            bar.advance()
    allx = np.concatenate(xs)
    extra = float(sum(Path(cfg.data_file).read_bytes())) if cfg.data_file else 0.0
    squares = list(ctx.map(_square, [(float(v), cfg.map_delay_s) for v in allx[:4]]))
    ctx.out.save_json("summary.json", {"sum": float(allx.sum()), "extra": extra, "squares": squares})
    ctx.out.save_json("timings.json", {"unit_wall_s": walls})
    ctx.timings.update({f"u{i}.wall_s": w for i, w in enumerate(walls)})
    return {"total": float(allx.sum()) + extra, "count": float(allx.size)}


SOURCE = StageDef("demo_source", "1", SourceConfig, source_run, doc="Demo: seeded numbers in checkpointed units.")


class SumConfig(StageConfig):
    scale: float = Field(1.0, description="multiplies the total")
    fail: bool = Field(False, description="raise, to test failure handling")


def sum_run(ctx: StageContext[SumConfig]) -> dict[str, float]:
    src = ctx.input("source")
    if ctx.config.fail:
        raise RuntimeError("demo failure requested")
    total = src.load_json("summary.json")["sum"] * ctx.config.scale
    ctx.out.save_json("total.json", {"total": total})
    return {"total": total}


SUM = StageDef("demo_sum", "1", SumConfig, sum_run, inputs={"source": InputSpec("demo_source")},
               doc="Demo: scales the sum of a demo_source.")


class CollectConfig(StageConfig):
    pass


def collect_run(ctx: StageContext[CollectConfig]) -> dict[str, float]:
    totals = [a.load_json("total.json")["total"] for a in ctx.input_list("sums")]
    ctx.out.save_json("all.json", totals)
    return {"n": float(len(totals))}


COLLECT = StageDef("demo_collect", "1", CollectConfig, collect_run,
                   inputs={"sums": InputSpec("demo_sum", many=True)}, doc="Demo: gathers several demo_sum.")

STAGES = [SOURCE, SUM, COLLECT]


class EchoConfig(StageConfig):
    pass


def echo_run(ctx: StageContext[EchoConfig]) -> dict[str, float]:
    return {"n": float(len(ctx.input_list("any")))}


ECHO = StageDef("demo_echo", "1", EchoConfig, echo_run, inputs={"any": InputSpec("*", many=True, optional=True)},
                doc="Demo: reads anything (used to test cycles).")
STAGES.append(ECHO)
