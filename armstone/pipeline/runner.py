"""Run a pipeline: keys in dependency order, a cache decision with its reason per stage, resume.

Keys come from configs and upstream keys only, so every decision is known before anything runs
(``--dry-run`` and ``pipeline status`` print them). An artifact counts as cached only after all
its files were re-hashed; a damaged one is reported as damaged and recomputed. A stage runs under
its key's lock; a second run that wants the same key waits, then reuses what the first one made.

A stage that finds an input damaged while reading it fails with :class:`DamagedArtifact`; the run
then recomputes that input (when its stage is part of the run) and runs the stage again.
"""

from __future__ import annotations

import math
import time
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field
from datetime import datetime, timezone
from pathlib import Path
from typing import Any

from armstone.errors import InputError
from armstone.pipeline.artifact import Artifact
from armstone.pipeline.errors import ConfigError, DamagedArtifact, StageFailed, StoreError
from armstone.pipeline.executor import LocalExecutor
from armstone.pipeline.fsutil import NO_SPACE, NO_WRITE, describe_os_error
from armstone.pipeline.keys import key_material, stage_key
from armstone.pipeline.progress import Progress, Reporter
from armstone.pipeline.reasons import stale_reasons
from armstone.pipeline.runs import RunFolder
from armstone.pipeline.spec import Pipeline, ResolvedStage
from armstone.pipeline.stage import StageContext
from armstone.pipeline.store import Store


@dataclass
class Decision:
    """What the runner will do with one stage, and why."""

    stage: str
    kind: str
    key: str
    status: str  # cached | stale | missing | damaged
    reason: str
    action: str = "run"  # run | cached

    def as_dict(self) -> dict[str, str]:
        return {"stage": self.stage, "kind": self.kind, "key": self.key, "status": self.status,
                "reason": self.reason, "action": self.action}


@dataclass
class RunResult:
    """Outcome of :meth:`Runner.run`."""

    pipeline: str
    decisions: list[Decision]
    artifacts: dict[str, Artifact] = field(default_factory=dict)
    metrics: dict[str, dict[str, float]] = field(default_factory=dict)
    folder: RunFolder | None = None


def _iso(t: float) -> str:
    return datetime.fromtimestamp(t, tz=timezone.utc).isoformat(timespec="milliseconds")


def _scalar_metrics(stage: str, metrics: Mapping[str, Any] | None) -> dict[str, float]:
    out: dict[str, float] = {}
    for k, v in (metrics or {}).items():
        try:
            x = float(v)
        except (TypeError, ValueError) as exc:
            raise StageFailed(stage, TypeError(f"metric {k!r} is not a scalar: {v!r}")) from exc
        out[str(k)] = x if math.isfinite(x) else (math.inf if x > 0 else -math.inf if x < 0 else math.nan)
    return out


def pipeline_keys(p: Pipeline) -> tuple[dict[str, str], dict[str, dict[str, Any]]]:
    """Every stage's key and key material, in dependency order."""
    keys: dict[str, str] = {}
    materials: dict[str, dict[str, Any]] = {}
    for st in p.stages.values():
        inputs = {slot: ([keys[r] for r in ref] if isinstance(ref, list) else keys[ref])
                  for slot, ref in sorted(st.inputs.items())}
        m = key_material(st.kind, st.stage.version, st.config_json, inputs, st.files)
        materials[st.name] = m
        keys[st.name] = stage_key(m)
    return keys, materials


class Runner:
    """Runs pipelines against one store."""

    def __init__(self, store: Store, reporter: Reporter, executor: Any = None) -> None:
        self.store = store
        self.reporter = reporter
        self.executor = executor or LocalExecutor()
        self.diagnostics_root = store.root / "diagnostics" if store is not None else Path("diagnostics")
        self._verified: set[str] = set()

    # ---- decisions ---------------------------------------------------------------------------
    def decide(self, p: Pipeline, force: Iterable[str] = (), only: Iterable[str] | None = None) -> list[Decision]:
        """Cache status of every stage (of ``only``, if given): cached, stale (with why), missing,
        or damaged (naming the first file that fails its checksum). Re-hashes cached artifacts."""
        force = set(force)
        wanted = None if only is None else set(only)
        keys, materials = pipeline_keys(p)
        out: list[Decision] = []
        for st in p.stages.values():
            if wanted is not None and st.name not in wanted:
                continue
            key = keys[st.name]
            if self.store.has(key):
                problems = self.store.check(key)
                if problems:
                    status, reason = "damaged", problems[0]
                else:
                    status, reason = "cached", "in the store"
                    self._verified.add(key)
            else:
                status, reason = stale_reasons(self.store.record_get(p.name, st.name), materials[st.name], key)
            d = Decision(st.name, st.kind, key, status, reason, "cached" if status == "cached" else "run")
            if st.name in force:
                d.action, d.reason = "run", "forced"
            out.append(d)
        return out

    def select(self, p: Pipeline, until: str | None = None, only: str | None = None) -> list[str]:
        """The stages a run touches: all, ``until`` and its upstream, or ``only`` one."""
        for flag, name in (("--until", until), ("--only", only)):
            if name is not None and name not in p.stages:
                from armstone.pipeline.schema import suggest

                raise ConfigError([InputError(f"{flag}: no stage {name!r} in the pipeline{suggest(name, set(p.stages))}",
                                              file=str(p.path))])
        if only is not None:
            return [only]
        if until is not None:
            return p.upstream_closure(until)
        return list(p.stages)

    # ---- running -----------------------------------------------------------------------------
    def run(self, p: Pipeline, force: Iterable[str] = (), until: str | None = None, only: str | None = None,
            dry_run: bool = False, runs_dir: Any = None) -> RunResult:
        force = set(force)
        for name in force:
            if name not in p.stages:
                raise ConfigError([InputError(f"--force: no stage {name!r} in the pipeline", file=str(p.path))])
        selected = self.select(p, until, only)
        keys, materials = pipeline_keys(p)
        decisions = self.decide(p, force, only=selected)
        result = RunResult(p.name, decisions)
        if dry_run:
            for d in decisions:
                self.reporter.line(_decision_line(d))
            return result
        folder = RunFolder.create(runs_dir, p, keys)
        result.folder = folder
        self.diagnostics_root = folder.dir / "diagnostics"
        self.reporter.log_to(folder.dir / "log.txt")
        self.reporter.info(f"pipeline {p.name}: {len(selected)} stage(s); run folder {folder.dir}")
        artifacts: dict[str, Artifact] = {}
        failed: str | None = None
        current = "interrupted"
        try:
            with self.reporter.live():
                for d in decisions:
                    current = d.stage
                    st = p.stages[d.stage]
                    art = self._stage_recovering(p, st, d, keys, materials, artifacts, set(selected))
                    artifacts[st.name] = art
                    result.metrics[st.name] = dict(art.metrics)
                    self.store.record_put(p.name, st.name, {**materials[st.name], "key": d.key, "time": _iso(time.time())})
        except BaseException as exc:
            failed = getattr(exc, "stage", None) or ("interrupted" if isinstance(exc, KeyboardInterrupt) else current)
            raise
        finally:
            result.artifacts = artifacts
            try:
                folder.finish(result.metrics, [d.as_dict() for d in decisions], failed)
            except StoreError as exc:
                if failed is None:
                    raise
                self.reporter.warn(str(exc))  # the failure that stopped the run is the one to report
            self.reporter.close_log()
            if hasattr(self.executor, "close"):
                self.executor.close()
        self.reporter.info(f"done: metrics in {folder.dir / 'metrics.json'}")
        return result

    def _stage_recovering(self, p: Pipeline, st: ResolvedStage, d: Decision, keys: dict[str, str],
                          materials: dict[str, dict[str, Any]], artifacts: dict[str, Artifact],
                          selected: set[str]) -> Artifact:
        """Run ``st``; if it finds an input damaged, recompute that input (if it is part of the run)
        and run ``st`` again. Each input is recomputed at most once."""
        redone: set[str] = set()
        while True:
            try:
                return self._stage(p, st, d, materials[st.name], self._inputs(p, st, keys, artifacts))
            except DamagedArtifact as exc:
                up = next((n for n, a in artifacts.items() if a.key == exc.key), None)
                if up is None or up in redone or up not in selected:
                    hint = (f"; run without --only/--until to recompute stage {up!r}" if up is not None
                            and up not in selected else "; run again to recompute it")
                    raise DamagedArtifact(exc.key, exc.problem + f" (an input of stage {st.name!r}){hint}") from exc
                redone.add(up)
                self.reporter.warn(f"{st.name}: its input {up} is damaged ({exc.problem}); recomputing {up}")
                artifacts.pop(up)
                ud = Decision(up, p.stages[up].kind, exc.key, "damaged", exc.problem, "run")
                artifacts[up] = self._stage(p, p.stages[up], ud, materials[up], self._inputs(p, p.stages[up], keys, artifacts))

    def run_stage(self, p: Pipeline, name: str) -> Artifact:
        """Run (or reuse) one stage whose inputs are already in the store, with no run folder.

        Sweeps schedule stages one by one through this.
        """
        keys, materials = pipeline_keys(p)
        st = p.stages[name]
        (d,) = self.decide(p, only=[name])
        return self._stage(p, st, d, materials[name], self._inputs(p, st, keys, {}))

    def _inputs(self, p: Pipeline, st: ResolvedStage, keys: dict[str, str],
                made: dict[str, Artifact]) -> dict[str, Artifact | list[Artifact]]:
        def one(name: str) -> Artifact:
            if name in made:
                return made[name]
            art = self.store.lookup(keys[name])
            if art is None:
                raise ConfigError([InputError(
                    f"input stage {name!r} is not in the store; run the pipeline without --only/--until first",
                    file=str(p.path), key=f"{st.name}.inputs")])
            made[name] = art
            return art

        return {slot: ([one(r) for r in ref] if isinstance(ref, list) else one(ref)) for slot, ref in st.inputs.items()}

    def run_decided(self, p: Pipeline, st: ResolvedStage, d: Decision, material: dict[str, Any],
                    inputs: dict[str, Artifact | list[Artifact]]) -> Artifact:
        """Run (or reuse, as ``d`` decided) stage ``st`` of ``p`` on ``inputs``, whose key material is
        ``material``: one stage outside a run folder, as a stage's own tests do."""
        return self._stage(p, st, d, material, inputs)

    def _stage(self, p: Pipeline, st: ResolvedStage, d: Decision, material: dict[str, Any],
               inputs: dict[str, Artifact | list[Artifact]]) -> Artifact:
        short = d.key[:12]
        if d.action == "cached":
            art = self.store.open(d.key) if d.key in self._verified and self.store.has(d.key) else self.store.lookup(d.key)
            if art is not None:
                self.reporter.info(f"  cached  {st.name} ({st.kind}) {short}")
                return art
            d.reason = "its artifact failed verification"
        if d.status == "damaged" and d.reason != "forced":
            d.reason = f"its artifact is damaged ({d.reason})"
        if self.store.read_only:
            raise StoreError(f"stage {st.name!r} has to run ({d.reason}), but the artifact store {self.store.root} "
                             f"is read-only ({self.store.read_only_why}); use a writable store with --store or "
                             "ARMSTONE_STORE")
        self.reporter.info(f"  run     {st.name} ({st.kind}) {short}: {d.reason}")

        def waiting(holder: str) -> None:
            self.reporter.info(f"          {st.name}: another run ({holder}) is making {short}; waiting for it")

        with self.store.lock(d.key, on_wait=waiting):
            left = self.store.clean_staging(d.key)
            if left:
                self.reporter.info(f"          {st.name}: removed {len(left)} staging folder(s) a failed write left")
            if d.reason != "forced":
                art = self.store.lookup(d.key)
                if art is not None:
                    self.reporter.info(f"          {st.name}: reusing {short}, made meanwhile by another run")
                    return art
            else:
                self.store.clear_units(d.key)
            return self._execute(p, st, d, material, inputs)

    def _execute(self, p: Pipeline, st: ResolvedStage, d: Decision, material: dict[str, Any],
                 inputs: dict[str, Artifact | list[Artifact]]) -> Artifact:
        units = self.store.units(d.key)
        done = [u.name for u in units.committed()]
        if done:
            self.reporter.info(f"          resuming {st.name}: {len(done)} unit(s) already done ({', '.join(done)})")
        staging = self.store.begin(d.key)
        memo = self.store.memo(st.kind, fresh=d.reason == "forced")
        ctx = StageContext(
            name=st.name, config=st.config.model_copy(deep=True), inputs=inputs, out=staging.writer, units=units,
            progress=Progress(self.reporter), log=self.reporter.stage_logger(st.name),
            map=self.executor.map, workers=getattr(self.executor, "workers", 1),
            diagnostics=self.diagnostics_root / st.name, memo=memo,
        )
        try:
            return self._execute_with(p, st, d, material, ctx, staging, units, memo, done)
        finally:
            memo.close()

    def _execute_with(self, p: Pipeline, st: ResolvedStage, d: Decision, material: dict[str, Any], ctx: StageContext,
                      staging: Any, units: Any, memo: Any, done: list[str]) -> Artifact:
        t0 = time.time()
        try:
            metrics = _scalar_metrics(st.name, st.stage.run(ctx))
            timings = _scalar_metrics(st.name, ctx.timings)
        except BaseException as exc:
            staging.abort()
            units.abandon()
            memo.abandon()
            if isinstance(exc, DamagedArtifact):
                self.store.discard(exc.key)
                raise
            if isinstance(exc, InputError | ConfigError | StageFailed | StoreError | KeyboardInterrupt):
                raise
            if _storage_problem(exc, self.store.root):
                raise StoreError(describe_os_error(exc, f"stage {st.name!r} wrote its files")) from exc
            raise StageFailed(st.name, exc) from exc
        t1 = time.time()
        art = self.store.commit(staging, units, {
            "stage": st.kind, "name": st.name, "pipeline": p.name, "version": st.stage.version,
            "config": st.config_json, "inputs": material["inputs"], "input_files": st.files,
            "started": _iso(t0), "ended": _iso(t1), "duration_s": round(t1 - t0, 6),
            "resumed_units": done, "metrics": {**metrics, **timings}, "timings": timings,
            **({"memo": used} if (used := memo.used()) else {}),
        })
        if used:
            reused = [u["unit"] for u in used if u["reused"]]
            made = [u["unit"] for u in used if not u["reused"]]
            self.reporter.info(f"          {st.name}: memo: reused {len(reused)} unit(s)"
                               + (f" ({', '.join(reused)})" if reused else "") + f", computed {len(made)}"
                               + (f" ({', '.join(made)})" if made else ""))
        self.reporter.info(f"          {st.name} done in {t1 - t0:.2f} s")
        return art


def _storage_problem(exc: BaseException, store_root: Path) -> bool:
    """A full disk anywhere, or a refused write inside the store: not the stage's fault."""
    if not isinstance(exc, OSError):
        return False
    if exc.errno in NO_SPACE:
        return True
    if exc.errno not in NO_WRITE or not exc.filename:
        return False
    try:
        Path(str(exc.filename)).resolve().relative_to(store_root.resolve())
    except ValueError:
        return False
    return True


def _decision_line(d: Decision) -> str:
    what = "cached" if d.action == "cached" else "would run"
    return f"  {what:<9} {d.stage} ({d.kind}) {d.key[:12]}" + ("" if d.action == "cached" else f": {d.reason}")
