"""Run a sweep's unique stages on a local process pool or on Ray, then gather its results."""

from __future__ import annotations

import concurrent.futures as cf
import multiprocessing
import os
from pathlib import Path
from typing import Any

from armstone.errors import ArmstoneError
from armstone.pipeline.progress import Reporter
from armstone.pipeline.runner import pipeline_keys
from armstone.pipeline.runs import default_runs_dir
from armstone.pipeline.spec import find_pipeline, load_pipeline
from armstone.pipeline.store import Store
from armstone.pipeline.sweep import PointState, Sweep, SweepFolder, Task, plan_tasks, schedule

_MAX_RETRIES = 2


def run_stage_task(req: dict[str, Any]) -> dict[str, Any]:
    """Worker side: run one stage of one point's pipeline against the shared store."""
    from armstone.pipeline.executor import LocalExecutor
    from armstone.pipeline.runner import Runner
    from armstone.stages import registry

    for k, v in req.get("env", {}).items():
        os.environ.setdefault(k, v)
    p = load_pipeline(Path(req["pipeline"]), registry(), req["overrides"])
    key = pipeline_keys(p)[0][req["stage"]]
    if key != req["stage_key"]:  # a config or pipeline file was edited after the sweep planned this run
        raise ArmstoneError(
            f"{req['stage']}: its files changed since the sweep started (key {req['stage_key'][:12]} planned, "
            f"{key[:12]} now); run the sweep again to plan with the new files"
        )
    if req.get("executor") == "ray":  # parallel work inside the stage goes to the same cluster
        from armstone.pipeline.ray_executor import RayExecutor

        inner: Any = RayExecutor(workers=req.get("workers", 1))
    else:
        inner = LocalExecutor(req.get("workers", 1))
    runner = Runner(Store(Path(req["store"])), Reporter(quiet=True, plain=True), inner)
    art = runner.run_stage(p, req["stage"])
    return {"key": art.key, "metrics": art.metrics}


class _LocalPool:
    """Process pool over the cores; tasks whose worker died are resubmitted on a fresh pool."""

    def __init__(self, workers: int) -> None:
        self.workers = workers
        self.pool = self._new()
        self.futures: dict[str, cf.Future] = {}
        self.requests: dict[str, dict[str, Any]] = {}
        self.tries: dict[str, int] = {}

    def _new(self) -> cf.ProcessPoolExecutor:
        return cf.ProcessPoolExecutor(self.workers, mp_context=multiprocessing.get_context("spawn"))

    def submit(self, req: dict[str, Any]) -> str:
        key = req["stage_key"]
        self.requests[key] = req
        self.futures[key] = self.pool.submit(run_stage_task, req)
        return key

    def wait(self, handles: list[str]) -> tuple[list[tuple[str, BaseException | None]], list[str]]:
        finished, _ = cf.wait([self.futures[h] for h in handles], return_when=cf.FIRST_COMPLETED)
        out: list[tuple[str, BaseException | None]] = []
        lost = False
        for h in handles:
            fut = self.futures[h]
            if fut in finished:
                err = fut.exception()
                if isinstance(err, cf.process.BrokenProcessPool):
                    lost = True
                else:
                    out.append((h, err))
        if lost:  # a worker died: everything still on that pool is lost; its partial artifacts are never trusted
            self.pool.shutdown(wait=False, cancel_futures=True)
            self.pool = self._new()
            reported = {h for h, _ in out}
            for h in handles:
                if h in reported:
                    continue
                self.tries[h] = self.tries.get(h, 0) + 1
                if self.tries[h] > _MAX_RETRIES:
                    out.append((h, RuntimeError(f"worker died {self.tries[h]} times running {self.requests[h]['stage']}")))
                else:
                    self.submit(self.requests[h])
        return out, []

    def close(self) -> None:
        self.pool.shutdown(wait=True, cancel_futures=True)


def run_sweep(sweep: Sweep, store_root: Path, reporter: Reporter, executor: str = "local", workers: int | None = None,
              address: str | None = None, runs_dir: Path | None = None, inner_workers: int = 1) -> SweepFolder:
    """Run every point not yet done; write per-point records, results.csv, summary.csv and plot.png."""
    from armstone.pipeline.executor import default_workers
    from armstone.pipeline.sweep_results import write_results
    from armstone.stages import registry

    path = find_pipeline(sweep.pipeline).resolve()
    reg = registry()
    pipelines = [load_pipeline(path, reg, sweep.overrides(i)) for i in range(len(sweep.points))]
    points = [PointState(i, sweep.points[i], pipeline_keys(p)[0]) for i, p in enumerate(pipelines)]
    tasks = plan_tasks(points, pipelines)
    store = Store(store_root, warn=reporter.warn)
    folder = SweepFolder(Path(runs_dir) if runs_dir else default_runs_dir(), sweep)
    done = {k for k in tasks if store.has(k)}
    workers = workers or default_workers()
    env = {k: v for k, v in os.environ.items() if k in ("ARMSTONE_PLUGINS", "PYTHONPATH")}
    reporter.info(f"sweep {sweep.name}: {len(points)} point(s), {len(tasks)} unique stage run(s), "
                  f"{len(done)} already in the store; {executor} executor, {workers} worker(s)")
    remaining = {pt.index: {pt.keys[s] for s in pipelines[pt.index].stages} - done for pt in points}
    failures: list[PointState] = []

    def request(t: Task) -> dict[str, Any]:
        return {"pipeline": str(path), "overrides": sweep.overrides(t.point), "stage": t.stage, "stage_key": t.key,
                "store": str(store.root), "env": env, "workers": inner_workers, "executor": executor}

    if executor == "ray":
        from armstone.pipeline.ray_executor import RaySweepBackend

        backend: Any = RaySweepBackend(address, workers, env)
    else:
        backend = _LocalPool(workers)
    with reporter.live(), reporter_points(reporter, len(points)) as bar:
        def finish_point(pt: PointState, err: str | None) -> None:
            if pt.state != "pending":
                return
            missing = [st for st in pipelines[pt.index].stages if not store.has(pt.keys[st])] if err is None else []
            if missing:  # a worker reported success but its artifact is not in the store
                err = f"{missing[0]}: artifact {pt.keys[missing[0]][:12]} is not in the store {store.root}"
            if err is None:
                pt.state = "done"
                for st in pipelines[pt.index].stages:
                    pt.metrics[st] = store.manifest(pt.keys[st]).get("metrics", {})
                    store.record_put(f"sweep-{sweep.name}-{pt.index:04d}", st, {"key": pt.keys[st]})
            else:
                pt.state, pt.error = "failed", err
                failures.append(pt)
                reporter.warn(f"point {pt.index} {pt.values} failed: {err}")
            folder.write_point(pt)
            bar.advance()

        for pt in points:
            if not remaining[pt.index]:
                finish_point(pt, None)

        to_run, ran = len(tasks) - len(done), [0]

        def on_done(t: Task, err: BaseException | None) -> None:
            ran[0] += 1
            if reporter.plain:  # the points bar can sit still for minutes; a log shows each finished run
                reporter.line(f"    {t.stage} {t.key[:12]} {'done' if err is None else 'failed'} "
                              f"({ran[0]}/{to_run} stage runs)")
            for i in sorted(t.points):
                pt = points[i]
                if err is not None:
                    finish_point(pt, f"{t.stage}: {type(err).__name__}: {err}")
                    continue
                remaining[i].discard(t.key)
                if not remaining[i]:
                    finish_point(pt, None)

        try:
            schedule(tasks, done, lambda t: backend.submit(request(t)), backend.wait, on_done)
        finally:
            backend.close()
    write_results(folder, sweep)
    ok = sum(p.state == "done" for p in points)
    reporter.info(f"sweep {sweep.name}: {ok}/{len(points)} point(s) done, {len(failures)} failed; results in {folder.dir}")
    for pt in failures:
        reporter.error(f"  failed point {pt.index} {pt.values}: {pt.error}")
    return folder


class reporter_points:  # noqa: N801 - a context manager used like a function
    """The one progress bar of a sweep: points done, failures included."""

    def __init__(self, reporter: Reporter, total: int) -> None:
        from armstone.pipeline.progress import Progress

        self.cm = Progress(reporter).task("points", total=total, unit="point")

    def __enter__(self) -> Any:
        return self.cm.__enter__()

    def __exit__(self, *exc: Any) -> None:
        self.cm.__exit__(*exc)
