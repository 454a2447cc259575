"""Run a sweep's unique stages on a local process pool or on Ray, then gather its results.

Each unique stage run is recorded in ``stage_runs/<key>.json`` of the sweep folder (its node, state
and, in ship mode, the bytes and seconds moved), and each point's record names the node that made
each of its stages (``store`` for one that was already in the store).
"""

from __future__ import annotations

import concurrent.futures as cf
import socket
import time
from datetime import datetime, timezone
from pathlib import Path
from typing import Any

from armstone.errors import InputError
from armstone.pipeline.executor import worker_pool
from armstone.pipeline.progress import Reporter
from armstone.pipeline.runner import pipeline_keys
from armstone.pipeline.runs import default_runs_dir
from armstone.pipeline.spec import Pipeline, find_pipeline, load_pipeline
from armstone.pipeline.stage import StageDef
from armstone.pipeline.store import Store
from armstone.pipeline.sweep import PointState, Sweep, SweepFolder, Task, plan_tasks, schedule
from armstone.pipeline.sweep_worker import run_stage_task

_MAX_RETRIES = 2


class _LocalPool:
    """Process pool over the cores; tasks whose worker died are resubmitted on a fresh pool."""

    def __init__(self, workers: int) -> None:
        self.workers = workers
        self.pool = self._new()
        self.futures: dict[str, cf.Future] = {}
        self.requests: dict[str, dict[str, Any]] = {}
        self.tries: dict[str, int] = {}

    def _new(self) -> cf.ProcessPoolExecutor:
        return worker_pool(self.workers)  # its workers die with the sweep's driver

    def submit(self, req: dict[str, Any]) -> str:
        key = req["stage_key"]
        self.requests[key] = req
        self.futures[key] = self.pool.submit(run_stage_task, req)
        return key

    def describe(self) -> str:
        return f"{self.workers} worker(s)"

    def wait(self, handles: list[str]) -> tuple[list[tuple[str, Any, BaseException | None]], list[str]]:
        finished, _ = cf.wait([self.futures[h] for h in handles], return_when=cf.FIRST_COMPLETED)
        out: list[tuple[str, Any, BaseException | None]] = []
        lost = False
        for h in handles:
            fut = self.futures[h]
            if fut in finished:
                err = fut.exception()
                if isinstance(err, cf.process.BrokenProcessPool):
                    lost = True
                elif err is not None:
                    out.append((h, None, err))
                else:
                    out.append((h, {**fut.result(), "node_label": _HOST}, None))
        if lost:  # a worker died: everything still on that pool is lost; its partial artifacts are never trusted
            self.pool.shutdown(wait=False, cancel_futures=True)
            self.pool = self._new()
            reported = {h for h, _, _ in out}
            for h in handles:
                if h in reported:
                    continue
                self.tries[h] = self.tries.get(h, 0) + 1
                if self.tries[h] > _MAX_RETRIES:
                    out.append((h, None, RuntimeError(f"worker died {self.tries[h]} times running {self.requests[h]['stage']}")))
                else:
                    self.submit(self.requests[h])
        return out, []

    def close(self) -> None:
        self.pool.shutdown(wait=True, cancel_futures=True)


_HOST = socket.gethostname()


def _resolved(p: Pipeline, stage: str, keys: dict[str, str]) -> dict[str, Any]:
    """What ship mode sends instead of pipeline files: the stage as resolved here, and its inputs' keys."""
    st = p.stages[stage]
    return {
        "kind": st.kind, "stage_def": st.stage, "config": st.config_json, "file_hashes": st.files,
        "file_paths": {rel: str(Path(rel) if Path(rel).is_absolute() else p.root / rel) for rel in st.files},
        "input_keys": {slot: ([keys[r] for r in ref] if isinstance(ref, list) else keys[ref])
                       for slot, ref in sorted(st.inputs.items())},
    }


def run_sweep(sweep: Sweep, store_root: Path, reporter: Reporter, registry: dict[str, StageDef], executor: str = "local",
              workers: int | None = None, address: str | None = None, runs_dir: Path | None = None,
              inner_workers: int = 1, store_mode: str = "auto") -> SweepFolder:
    """Run every point not yet done; write per-point records, results.csv, summary.csv and plot.png.

    ``store_mode`` (``shared``, ``ship`` or ``auto``) says how Ray workers reach the store
    (:mod:`armstone.pipeline.sweep_ray`); the local pool always shares it.
    """
    from armstone.pipeline.executor import default_workers
    from armstone.pipeline.ray_executor import driver_env, ray_init
    from armstone.pipeline.sweep_results import write_results

    if executor == "local" and store_mode == "ship":
        raise InputError("ship mode moves artifacts through Ray's object store; use it with --executor ray",
                         file="--store-mode")
    path = find_pipeline(sweep.pipeline).resolve()
    pipelines = [load_pipeline(path, registry, sweep.overrides(i)) for i in range(len(sweep.points))]
    points = [PointState(i, sweep.points[i], pipeline_keys(p)[0]) for i, p in enumerate(pipelines)]
    tasks = plan_tasks(points, pipelines)
    workers = workers or default_workers()
    env = driver_env()
    started = ray_init(address, workers, env) if executor == "ray" else False  # a bad address writes nothing
    store = Store(store_root, warn=reporter.warn)
    folder = SweepFolder(Path(runs_dir) if runs_dir else default_runs_dir(), sweep)
    done = {k for k in tasks if store.has(k)}
    if executor == "ray":
        from armstone.pipeline.sweep_ray import RaySweepBackend

        try:
            backend: Any = RaySweepBackend(store, started, store_mode)
        except BaseException:
            if started:
                import ray

                ray.shutdown()
            raise
    else:
        backend = _LocalPool(workers)
    reporter.info(f"sweep {sweep.name}: {len(points)} point(s), {len(tasks)} unique stage run(s), "
                  f"{len(done)} already in the store; {executor} executor, {backend.describe()}")
    remaining = {pt.index: {pt.keys[s] for s in pipelines[pt.index].stages} - done for pt in points}
    runs = folder.read_stage_runs()
    failures: list[PointState] = []

    def request(t: Task) -> dict[str, Any]:
        req = {"pipeline": str(path), "overrides": sweep.overrides(t.point), "stage": t.stage, "stage_key": t.key,
               "env": env, "workers": inner_workers, "executor": executor}
        if getattr(backend, "mode", "shared") == "ship":
            return {**req, "resolved": _resolved(pipelines[t.point], t.stage, points[t.point].keys)}
        return {**req, "store": str(store.root), "registry": registry}

    with reporter.live(), reporter_points(reporter, len(points)) as bar:
        def finish_point(pt: PointState, err: str | None) -> None:
            if pt.state != "pending":
                return
            missing = [st for st in pipelines[pt.index].stages if not store.has(pt.keys[st])] if err is None else []
            if missing:  # a worker reported success but its artifact is not in the store
                err = f"{missing[0]}: artifact {pt.keys[missing[0]][:12]} is not in the store {store.root}"
            pt.nodes = {st: runs[pt.keys[st]]["node"] if runs.get(pt.keys[st], {}).get("state") == "done" else "store"
                        for st in pipelines[pt.index].stages}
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
            else:  # `sweep status` shows its keys, and where each stage ran, while the sweep runs
                pt.nodes = {st: "store" if pt.keys[st] in done else "-" for st in pipelines[pt.index].stages}
                folder.write_point(pt)

        to_run, ran = len(tasks) - len(done), [0]

        def on_done(t: Task, result: dict[str, Any] | None, err: BaseException | None) -> None:
            ran[0] += 1
            node = (result or {}).get("node_label")
            record = {"stage": t.stage, "key": t.key, "state": "done" if err is None else "failed", "node": node or "-",
                      "time": datetime.now(timezone.utc).isoformat(timespec="seconds"), **_ship_figures(result)}
            if err is not None:
                record["error"] = f"{type(err).__name__}: {err}"
            runs[t.key] = record
            folder.write_stage_run(record)
            # the points bar can sit still for minutes; a line for each finished run says where it ran
            reporter.line(f"    {t.stage} {t.key[:12]} {record['state']}" + (f" on {node}" if node else "")
                          + f" ({ran[0]}/{to_run} stage runs)")
            for i in sorted(t.points):
                pt = points[i]
                if err is not None:
                    finish_point(pt, f"{t.stage}: {type(err).__name__}: {err}")
                    continue
                remaining[i].discard(t.key)
                if not remaining[i]:
                    finish_point(pt, None)

        t0 = time.perf_counter()
        try:
            schedule(tasks, done, lambda t: backend.submit(request(t)), backend.wait, on_done)
        finally:
            backend.close()
    write_results(folder, sweep)
    ok = sum(p.state == "done" for p in points)
    reporter.info(f"sweep {sweep.name}: {ok}/{len(points)} point(s) done, {len(failures)} failed in "
                  f"{time.perf_counter() - t0:.0f} s; results in {folder.dir}")
    for pt in failures:
        reporter.error(f"  failed point {pt.index} {pt.values}: {pt.error}")
    return folder


def _ship_figures(result: dict[str, Any] | None) -> dict[str, Any]:
    ship = (result or {}).get("ship")
    return {"ship": {k: round(v, 6) if isinstance(v, float) else v for k, v in ship.items()}} if ship else {}


class reporter_points:  # noqa: N801 - a context manager used like a function
    """The one progress bar of a sweep: points done, failures included."""

    def __init__(self, reporter: Reporter, total: int) -> None:
        from armstone.pipeline.progress import Progress

        self.cm = Progress(reporter).task("points", total=total, unit="point")

    def __enter__(self) -> Any:
        return self.cm.__enter__()

    def __exit__(self, *exc: Any) -> None:
        self.cm.__exit__(*exc)
