"""``armstone sweep run | status``: registered on the main app by armstone.cli.

The engine does not import the stages: :func:`register` is handed the function that lists them.
"""

# No ``from __future__ import annotations``: typer reads every command's signature when it builds
# the command line, and string annotations cost it an eval (and a compile) each, on every run.
import json
from collections.abc import Callable
from pathlib import Path
from typing import Annotated, Any, Optional

import typer

sweep_app = typer.Typer(no_args_is_help=True, help="Sweeps: one pipeline run per point of a grid of overrides. "
                        "`armstone sweep PIPELINE --axis KEY.PATH=V1,V2` is short for `armstone sweep run ...`.")

#: The stage registry's source, set by :func:`register` (armstone.stages.registry in the CLI).
_stage_registry: list[Callable[[], dict[str, Any]]] = []


def _sweep(target: str, axes: list[str], zips: list[str], sets: list[str], name: str | None) -> Any:
    from armstone.errors import InputError
    from armstone.pipeline.sweep import build_sweep, load_sweep_file

    path = Path(target)
    if path.suffix in (".yaml", ".yml") and path.is_file() and path.parent.name == "sweeps":
        if axes or zips:
            raise InputError("give axes in the sweep file or on the command line, not both", file=target)
        return load_sweep_file(path)

    def split(items: list[str], flag: str) -> dict[str, str]:
        out = {}
        for it in items:
            k, sep, v = it.partition("=")
            if not sep or not k:
                raise InputError(f"expected KEY.PATH=V1,V2,... or KEY.PATH=START:STOP, got {it!r}", file=flag)
            out[k.strip()] = v
        return out

    if not axes and not zips:
        raise InputError("a sweep needs at least one --axis (or a sweeps/*.yaml file)", file="armstone sweep")
    return build_sweep(target, split(axes, "--axis"), split(zips, "--zip"), sets, name)


@sweep_app.command("run")
def sweep_run(
    target: Annotated[str, typer.Argument(help="a pipeline (file or name), or a sweeps/*.yaml file")],
    axis: Annotated[list[str], typer.Option("--axis", help="KEY.PATH=V1,V2 or KEY.PATH=0:10 (combined in full)")] = [],
    zip_: Annotated[list[str], typer.Option("--zip", help="KEY.PATH=V1,V2 varied together with other --zip axes")] = [],
    sets: Annotated[list[str], typer.Option("--set", help="override for every point")] = [],
    name: Annotated[Optional[str], typer.Option("--name", help="sweep name (default: pipeline and a hash)")] = None,
    executor: Annotated[Optional[str], typer.Option("--executor", help="local (process pool, the default) or ray (the default with --address)")] = None,
    address: Annotated[Optional[str], typer.Option("--address", help="Ray cluster address HOST:PORT (what `ray start --head` printed); none starts a local one")] = None,
    store_mode: Annotated[str, typer.Option("--store-mode", help="how Ray workers reach the store: shared (they see its path), ship (through Ray's object store, no shared file system) or auto (probe)")] = "auto",
    workers: Annotated[Optional[int], typer.Option("--workers", help="parallel stage runs")] = None,
    quiet: Annotated[bool, typer.Option("--quiet", "-q", help="only errors")] = False,
    store: Annotated[Optional[Path], typer.Option("--store", help="artifact store (default $ARMSTONE_STORE or ./.armstone)")] = None,
    runs_dir: Annotated[Optional[Path], typer.Option("--runs-dir", help="run folders (default $ARMSTONE_RUNS or ./runs)")] = None,
) -> None:
    """Run every point of a sweep that is not done yet; failures are listed at the end (exit 1)."""
    from armstone.errors import InputError
    from armstone.pipeline.progress import Reporter
    from armstone.pipeline.store import default_store_root
    from armstone.pipeline.sweep_ray import STORE_MODES
    from armstone.pipeline.sweep_run import run_sweep

    executor = executor or ("ray" if address else "local")
    if executor not in ("local", "ray"):
        raise InputError(f"unknown executor {executor!r}; use local or ray", file="--executor")
    if store_mode not in STORE_MODES:
        raise InputError(f"unknown store mode {store_mode!r}; use {', '.join(STORE_MODES)}", file="--store-mode")
    if address and executor != "ray":
        raise InputError("--address names a Ray cluster, which the local executor does not use; drop one of them",
                         file="--address")
    sw = _sweep(target, axis, zip_, sets, name)
    stages = _stage_registry[-1]()
    folder = run_sweep(sw, (store or default_store_root()).resolve(), Reporter(quiet=quiet), stages, executor,
                       workers, address, runs_dir, store_mode=store_mode)
    if any(p["state"] != "done" for p in folder.read_points()):
        raise typer.Exit(1)


@sweep_app.command("status")
def sweep_status(
    target: Annotated[str, typer.Argument(help="sweep name, sweeps/*.yaml file, or the pipeline given to run")],
    axis: Annotated[list[str], typer.Option("--axis", help="the --axis given to run (finds the same sweep)")] = [],
    zip_: Annotated[list[str], typer.Option("--zip", help="the --zip given to run")] = [],
    sets: Annotated[list[str], typer.Option("--set", help="the --set given to run")] = [],
    name: Annotated[Optional[str], typer.Option("--name", help="the --name given to run")] = None,
    json_out: Annotated[bool, typer.Option("--json", help="print JSON for scripts")] = False,
    runs_dir: Annotated[Optional[Path], typer.Option("--runs-dir", help="run folders (default $ARMSTONE_RUNS or ./runs)")] = None,
) -> None:
    """Each point's state (done, failed, pending); exit 1 unless all are done."""
    from armstone.pipeline.runs import default_runs_dir

    base = (runs_dir or default_runs_dir()) / "sweeps"
    sweep_name = target if (base / target).is_dir() else _sweep(target, axis, zip_, sets, name).name
    folder = base / sweep_name
    if not (folder / "sweep.json").is_file():
        from armstone.errors import InputError

        raise InputError(f"no sweep {sweep_name!r} under {base}", file=target)
    from armstone.pipeline.sweep import read_stage_runs

    spec = json.loads((folder / "sweep.json").read_text())
    recs = {r["index"]: r for r in (json.loads(f.read_text()) for f in (folder / "points").glob("*.json"))}
    runs = read_stage_runs(folder)
    rows = [{"index": i, "values": v, "state": recs.get(i, {}).get("state", "pending"),
             "error": recs.get(i, {}).get("error", ""), "nodes": _nodes(recs.get(i, {}), runs)}
            for i, v in enumerate(spec["points"])]
    if json_out:
        typer.echo(json.dumps(rows, indent=2))
    else:
        for r in rows:
            typer.echo(f"{r['index']:4d}  {r['state']:<8} {json.dumps(r['values'])}" + (f"  {r['error']}" if r["error"] else ""))
            if r["nodes"]:
                typer.echo("        ran on: " + ", ".join(f"{st} {node}" for st, node in r["nodes"].items()))
        counts = {s: sum(r["state"] == s for r in rows) for s in ("done", "failed", "pending")}
        typer.echo(f"{spec['name']}: " + ", ".join(f"{n} {s}" for s, n in counts.items()) + f"; results in {folder}")
    if any(r["state"] != "done" for r in rows):
        raise typer.Exit(1)


def _nodes(point: dict[str, Any], runs: dict[str, dict[str, Any]]) -> dict[str, str]:
    """Stage -> the node that made it ("store": it was in the store before; "-": not run yet)."""
    out = {st: node for st, node in point.get("nodes") or []}  # in pipeline order
    for st, key in (point.get("keys") or {}).items():
        rec = runs.get(key)
        if rec is not None:
            out[st] = rec["node"] if rec.get("state") == "done" else f"{rec.get('node', '-')} (failed)"
        out.setdefault(st, "-")
    return out


def register(app: typer.Typer, registry: Callable[[], dict[str, Any]]) -> None:
    """Add ``sweep`` to ``app``; ``registry()`` gives the stages by name when a sweep runs."""
    _stage_registry.append(registry)
    app.add_typer(sweep_app, name="sweep")
