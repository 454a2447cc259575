"""The ``armstone`` command: parse arguments, call the engine, map exceptions to exit codes.

Exit codes: 0 ok, 1 a stage failed (or status found stale stages, or verify found damage),
2 usage, config or store error (not a directory, no permission, a full disk), 3 metric
regression or a broken ``require:`` of the pipeline, 130 interrupted.
"""

# No ``from __future__ import annotations``: typer reads every command's signature when it builds
# the command line, and string annotations cost it an eval (and a compile) each, on every run.
import contextlib
import json
import sys
from collections.abc import Iterator
from pathlib import Path
from typing import Annotated, Any, Optional

import typer

from armstone import __version__
from armstone.errors import ArmstoneError, InputError

_ROOT = dict(add_completion=False, no_args_is_help=True, rich_markup_mode=None,
             help="armstone: mobile 3D printing pipelines (task -> IRM -> TCPP -> MPC -> evaluation).")
app = typer.Typer(**_ROOT)
pipeline_app = typer.Typer(no_args_is_help=True, help="Run and inspect pipelines.")
artifacts_app = typer.Typer(no_args_is_help=True, help="Inspect and clean the artifact store.")
metrics_app = typer.Typer(no_args_is_help=True, help="Show, compare and check run metrics.")
app.add_typer(pipeline_app, name="pipeline")
app.add_typer(artifacts_app, name="artifacts")
app.add_typer(metrics_app, name="metrics")

StoreOpt = Annotated[Optional[Path], typer.Option("--store", help="artifact store (default $ARMSTONE_STORE or ./.armstone)")]
PipelineArg = Annotated[str, typer.Argument(help="pipeline file, or a name in pipelines/")]
RunArg = Annotated[str, typer.Argument(help="run folder, pipeline name, or latest")]
RunsOpt = Annotated[Optional[Path], typer.Option("--runs-dir", help="run folders (default $ARMSTONE_RUNS or ./runs)")]
SetOpt = Annotated[list[str], typer.Option("--set", help="override a config key: STAGE.KEY.PATH=VALUE (repeatable)")]
JsonOpt = Annotated[bool, typer.Option("--json", help="print JSON for scripts")]


class _Exit(Exception):
    def __init__(self, code: int) -> None:
        self.code = code


def _fail(code: int, text: str) -> None:
    typer.echo(text, err=True)
    raise _Exit(code)


def _store(path: Path | None, reporter: Any = None) -> Any:
    from armstone.pipeline.store import Store, default_store_root

    return Store(path or default_store_root(), warn=(reporter.warn if reporter else lambda m: typer.echo(f"warning: {m}", err=True)))


def _load(pipeline: str, sets: list[str]) -> Any:
    with _collector_paused(), _pydantic_plugins_off():
        from armstone.pipeline.spec import find_pipeline, load_pipeline
        from armstone.stages import registry

        return load_pipeline(find_pipeline(pipeline), registry(), sets)


@contextlib.contextmanager
def _collector_paused() -> Iterator[None]:
    """Python's cycle collector off while the stage registry loads and the pipeline resolves, and
    what that made moved out of its sight afterwards (``gc.freeze``).

    Loading makes tens of thousands of objects that live as long as the process (the config
    models, their validators and serializers, the settings dataclasses, the resolved pipeline);
    otherwise every later collection, the running stages' too, would walk them again. Objects
    frozen are still freed when nothing refers to them; only cyclic garbage made while loading
    stays until the process ends. The collector is back on before any stage runs. A warm smoke
    no-op: 1,658 M instructions against 1,729 M (valgrind cachegrind).
    """
    import gc

    global _COLLECTOR_PAUSED_BY_MAIN
    was_on = gc.isenabled() or _COLLECTOR_PAUSED_BY_MAIN
    _COLLECTOR_PAUSED_BY_MAIN = False
    gc.disable()
    try:
        yield
    finally:
        if _FREEZE_AFTER_LOAD:
            gc.freeze()
        if was_on:
            gc.enable()


#: :func:`main` turned the collector off for a ``pipeline`` command line, whose every command loads
#: its pipeline first (:func:`_load`): the pause then starts with the command line's parsing, which
#: imports pydantic (typer's parameter adapters), and :func:`_collector_paused` ends it. A warm
#: smoke no-op: 16 M instructions fewer (valgrind cachegrind).
_COLLECTOR_PAUSED_BY_MAIN = False


@contextlib.contextmanager
def _pydantic_plugins_off() -> Iterator[None]:
    """In the command's own process, pydantic's plugins off while the stage configs are built.

    The first model pydantic builds looks for plugins through the entry points of every installed
    distribution: 29 M instructions of a warm smoke no-op's 1,439 M (valgrind cachegrind). The
    config models are armstone's own; no plugin is to watch them (typer builds its parameters'
    adapters so too). A ``PYDANTIC_DISABLE_PLUGINS`` the user set is kept, and the variable is
    gone again before any stage runs: what a stage builds, in this process or in its workers,
    sees the user's plugins.
    """
    import os

    if not _FREEZE_AFTER_LOAD or "PYDANTIC_DISABLE_PLUGINS" in os.environ:
        yield
        return
    os.environ["PYDANTIC_DISABLE_PLUGINS"] = "__all__"
    try:
        yield
    finally:
        os.environ.pop("PYDANTIC_DISABLE_PLUGINS", None)


#: Freeze what loading made (:func:`_collector_paused`) only in a process that is the command
#: itself (:func:`main` from the command line): a caller that runs the CLI in its own process (a
#: test suite, a notebook) keeps its collector's sight of everything it made before and after.
_FREEZE_AFTER_LOAD = False


@app.callback(invoke_without_command=True)
def _main(version: Annotated[bool, typer.Option("--version", help="print the version")] = False) -> None:
    if version:
        typer.echo(f"armstone {__version__}")
        raise typer.Exit(0)


@pipeline_app.command("run")
def pipeline_run(
    pipeline: Annotated[str, typer.Argument(help="pipeline file, or a name in pipelines/")],
    sets: SetOpt = [],
    force: Annotated[list[str], typer.Option("--force", help="re-run this stage even if cached (repeatable)")] = [],
    until: Annotated[Optional[str], typer.Option("--until", help="run this stage and what it needs, no further")] = None,
    only: Annotated[Optional[str], typer.Option("--only", help="run only this stage (its inputs must be in the store)")] = None,
    dry_run: Annotated[bool, typer.Option("--dry-run", help="say what would run and why; write nothing")] = False,
    workers: Annotated[Optional[int], typer.Option("--workers", help="processes for parallel work inside stages")] = None,
    executor: Annotated[str, typer.Option("--executor", help="local (process pool) or ray")] = "local",
    address: Annotated[Optional[str], typer.Option("--address", help="Ray cluster address (with --executor ray)")] = None,
    quiet: Annotated[bool, typer.Option("--quiet", "-q", help="only errors")] = False,
    store: StoreOpt = None,
    runs_dir: RunsOpt = None,
    live: Annotated[bool, typer.Option("--live", help="show the simulation live in Foxglove over the SDK's "
                                       "WebSocket server (off by default; connect to ws://HOST:PORT)")] = False,
    live_host: Annotated[str, typer.Option("--live-host", help="address the live server listens on "
                                           "(loopback unless you name another)")] = "127.0.0.1",
    live_port: Annotated[int, typer.Option("--live-port", help="port of the live server (0: any free port)")] = 8765,
    live_wait: Annotated[float, typer.Option("--live-wait", min=0.0, help="with --live: seconds to wait for a Foxglove "
                                             "client to subscribe to /tf before simulating (0: do not wait)")] = 0.0,
) -> None:
    """Run a pipeline: cached stages are skipped, the rest run, each saying why."""
    p = _load(pipeline, sets)  # first: the engine's own models are built while loading (_load)
    from armstone.pipeline.progress import Reporter
    from armstone.pipeline.requirements import broken_requirements
    from armstone.pipeline.runner import Runner

    reporter = Reporter(quiet=quiet)
    ex = _executor(executor, workers, address)
    if live:
        from armstone.io.foxglove_live import start_live

        port = start_live(live_host, live_port, wait_s=live_wait)
        typer.echo(f"live view: ws://{live_host}:{port} (Foxglove: Open connection > Foxglove WebSocket)")
    try:
        result = Runner(_store(store, reporter), reporter, ex).run(p, force=force, until=until, only=only,
                                                                   dry_run=dry_run, runs_dir=runs_dir)
    finally:
        if live:
            from armstone.io.foxglove_live import stop_live

            stop_live()
    if not dry_run and result.folder is not None:
        _write_run_reports(p, result, sets)
    broken = broken_requirements({n: st.require for n, st in p.stages.items()}, result.metrics)
    if broken:
        _fail(3, "\n".join(["the run finished, but its results break what the pipeline requires:", *broken]))


def _write_run_reports(p: Any, result: Any, sets: list[str]) -> None:
    """The run's own copy of each report page, headed by the date, command line, overrides and commit."""
    import shlex
    from datetime import datetime, timezone

    from armstone.viz.report_header import git_commit, with_run_header

    reports = [(name, art) for name, art in result.artifacts.items() if p.stages[name].kind == "report"]
    if not reports:
        return
    package = Path(__file__).resolve().parent
    fields = [
        ("date", datetime.now(timezone.utc).strftime("%Y-%m-%d %H:%M:%S UTC")),
        ("command", shlex.join(["armstone", *sys.argv[1:]])),
        ("overrides", ", ".join(sets) if sets else "none"),
        ("armstone", f"{__version__}, commit {git_commit(package.parent)}"),
        ("pipeline", str(p.path)),
        ("run folder", str(result.folder.dir)),
    ]
    for name, art in reports:
        out = result.folder.dir if len(reports) == 1 else result.folder.dir / name
        out.mkdir(parents=True, exist_ok=True)
        for page in ("report.html", "timings.html"):
            if art.exists(page):
                (out / page).write_text(with_run_header(art.path(page).read_text(), fields, art.dir))


def _executor(kind: str, workers: int | None, address: str | None) -> Any:
    if kind == "local":
        from armstone.pipeline.executor import LocalExecutor

        return LocalExecutor(workers)
    if kind == "ray":
        from armstone.pipeline.ray_executor import RayExecutor

        return RayExecutor(address=address, workers=workers)
    raise InputError(f"unknown executor {kind!r}; use local or ray", file="--executor")


@pipeline_app.command("status")
def pipeline_status(pipeline: PipelineArg, sets: SetOpt = [], json_out: JsonOpt = False, store: StoreOpt = None) -> None:
    """Each stage as cached, stale (with why) or missing; exit 1 when anything is not cached."""
    p = _load(pipeline, sets)
    from armstone.pipeline.progress import Reporter
    from armstone.pipeline.runner import Runner

    decisions = Runner(_store(store), Reporter(quiet=True)).decide(p)
    if json_out:
        typer.echo(json.dumps([d.as_dict() for d in decisions], indent=2))
    else:
        from armstone.cli_views import status_table

        status_table(p.name, decisions)
    if any(d.status != "cached" for d in decisions):
        raise _Exit(1)


@pipeline_app.command("dag")
def pipeline_dag(pipeline: PipelineArg, sets: SetOpt = [],
                 dot: Annotated[bool, typer.Option("--dot", help="Graphviz dot output")] = False) -> None:
    """The stages and their input edges."""
    from armstone.cli_views import dag_text

    typer.echo(dag_text(_load(pipeline, sets), dot))


@pipeline_app.command("show")
def pipeline_show(pipeline: PipelineArg, sets: SetOpt = [], json_out: JsonOpt = False) -> None:
    """The fully resolved pipeline: every stage's config after merging and overrides, and its key."""
    p = _load(pipeline, sets)
    import yaml

    from armstone.pipeline.runner import pipeline_keys
    from armstone.pipeline.spec import dump_resolved

    keys, _ = pipeline_keys(p)
    text = dump_resolved(p, keys)
    typer.echo(json.dumps(yaml.safe_load(text), indent=2) if json_out else text)


@app.command("stages")
def stages_cmd(name: Annotated[Optional[str], typer.Argument(help="one stage")] = None, json_out: JsonOpt = False) -> None:
    """Every registered stage: its inputs and config keys with defaults, units and docs."""
    from armstone.pipeline.describe import describe_stage
    from armstone.stages import registry

    reg = registry()
    if name is not None and name not in reg:
        from armstone.pipeline.schema import suggest

        raise InputError(f"no stage {name!r}{suggest(name, set(reg))}", file="armstone stages")
    docs = [describe_stage(s) for n, s in reg.items() if name in (None, n)]
    if json_out:
        typer.echo(json.dumps(docs, indent=2, default=str))
    else:
        from armstone.cli_views import stages_text

        stages_text(docs)


@artifacts_app.command("ls")
def artifacts_ls(json_out: JsonOpt = False, store: StoreOpt = None) -> None:
    """Every artifact in the store (not verified: `artifacts verify` re-hashes them)."""
    from armstone.cli_views import artifacts_table
    from armstone.pipeline.errors import StoreError

    s = _store(store)
    rows = []
    for k in s.keys():
        try:
            man = s.manifest(k)
        except (StoreError, ValueError):
            man = {"key": k, "stage": "? (unreadable manifest)"}
        rows.append({"name": "", "pipeline": "", "ended": "", "duration_s": 0.0, **man, "size_bytes": s.size_bytes(k)})
    if json_out:
        typer.echo(json.dumps([{k: r.get(k) for k in ("key", "stage", "name", "pipeline", "ended", "duration_s", "size_bytes")}
                               for r in rows], indent=2))
    else:
        artifacts_table(rows)
        from armstone.cli_views import memo_lines

        memo_lines(s.memo_sizes())


@artifacts_app.command("show")
def artifacts_show(key: Annotated[str, typer.Argument(help="a key or a unique prefix")], store: StoreOpt = None) -> None:
    """An artifact's manifest, after re-hashing its files; exit 1 if it is damaged."""
    s = _store(store)
    full = s.resolve_prefix(key)
    problems = s.check(full)
    if problems:
        _fail(1, f"artifact {full[:12]} is damaged: {problems[0]}\n"
                 "`armstone artifacts verify` lists every damaged file; the next run that needs it recomputes it")
    typer.echo(json.dumps(s.manifest(full), indent=2))


@artifacts_app.command("verify")
def artifacts_verify(
    keys: Annotated[Optional[list[str]], typer.Argument(help="keys or unique prefixes")] = None,
    every: Annotated[bool, typer.Option("--all", help="every artifact, checkpoint and memo entry in the store")] = False,
    json_out: JsonOpt = False,
    store: StoreOpt = None,
) -> None:
    """Re-hash every file of the named artifacts (or --all) and list each damaged file; exit 1 on damage.

    Nothing is changed: the next run that needs a damaged artifact recomputes it.
    """
    if not keys and not every:
        raise InputError("name one or more artifact keys, or --all", file="armstone artifacts verify")
    s = _store(store)
    wanted = s.keys() if every else [s.resolve_prefix(k) for k in keys or []]
    results = [(k, s.stage_of(k), s.check(k, every=True)) for k in wanted]
    units = s.check_units() + s.check_memo() if every else []
    if json_out:
        typer.echo(json.dumps({"artifacts": [{"key": k, "stage": st, "damaged": p} for k, st, p in results],
                               "checkpoints": [{"unit": u, "damaged": [p]} for u, p in units]}, indent=2))
    else:
        from armstone.cli_views import verify_lines

        verify_lines(results, units, s.root)
    if any(p for _, _, p in results) or units:
        raise _Exit(1)


@artifacts_app.command("gc")
def artifacts_gc(
    dry_run: Annotated[bool, typer.Option("--dry-run", help="list what would go")] = False,
    everything: Annotated[bool, typer.Option("--all", help="remove every artifact, recorded or not")] = False,
    store: StoreOpt = None,
) -> None:
    """Remove artifacts no pipeline's latest run uses, dead staging folders and stale checkpoints.

    Nothing whose lock is held (a stage running now) or that belongs to a live process is removed.
    """
    from armstone.pipeline.store_gc import collect

    s = _store(store)
    items = collect(s, set() if everything else s.recorded_keys(), dry_run=dry_run)
    for it in items:
        if it.removed:
            typer.echo(("would remove " if dry_run else "removed ") + it.path)
        else:
            typer.echo(f"kept {it.path} ({it.why})")
    n = sum(it.removed for it in items)
    kept = len(items) - n
    typer.echo(f"{n} item(s)" + (f"; {kept} kept because in use" if kept else ""))


@metrics_app.command("show")
def metrics_show(run: Annotated[str, typer.Argument(help="run folder, pipeline name, or latest")],
                 json_out: JsonOpt = False, runs_dir: RunsOpt = None) -> None:
    """Every stage's metrics of a run."""
    from armstone.pipeline.runs import find_run

    folder = find_run(run, runs_dir)
    m = folder.metrics()
    if json_out:
        typer.echo(json.dumps(m, indent=2))
    else:
        from armstone.cli_views import metrics_table

        metrics_table(folder.dir, m)


@metrics_app.command("diff")
def metrics_diff(
    run_a: Annotated[str, typer.Argument(help="run A: folder, pipeline name, or latest")],
    run_b: Annotated[str, typer.Argument(help="run B: folder, pipeline name, or latest")],
    changed: Annotated[bool, typer.Option("--changed", help="only metrics whose values differ (or exist in one run only)")] = False,
    only: Annotated[list[str], typer.Option("--only", help="glob of metric names to show, e.g. 'evaluate.*ee*' (repeatable)")] = [],
    json_out: JsonOpt = False,
    runs_dir: RunsOpt = None,
) -> None:
    """Two runs' metrics side by side."""
    from fnmatch import fnmatchcase

    from armstone.pipeline.metrics import flatten
    from armstone.pipeline.runs import find_run

    a, b = find_run(run_a, runs_dir), find_run(run_b, runs_dir)
    fa, fb = flatten(a.metrics()), flatten(b.metrics())
    keep = {k for k in set(fa) | set(fb)
            if (not only or any(fnmatchcase(k, g) for g in only)) and (not changed or fa.get(k) != fb.get(k))}
    fa, fb = {k: v for k, v in fa.items() if k in keep}, {k: v for k, v in fb.items() if k in keep}
    if json_out:
        typer.echo(json.dumps({k: {"a": fa.get(k), "b": fb.get(k)} for k in sorted(set(fa) | set(fb))}, indent=2))
    else:
        from armstone.cli_views import diff_table

        diff_table(a.dir, b.dir, fa, fb)


@metrics_app.command("check")
def metrics_check(run: RunArg, baseline: Annotated[Path, typer.Option("--baseline", help="baseline YAML file")],
                  json_out: JsonOpt = False, runs_dir: RunsOpt = None) -> None:
    """Compare a run with a committed baseline; exit 3 on any regression."""
    from armstone.pipeline.metrics import check, flatten, load_baseline
    from armstone.pipeline.runs import find_run

    folder = find_run(run, runs_dir)
    rows = check(flatten(folder.metrics()), load_baseline(baseline))
    if json_out:
        typer.echo(json.dumps([{"metric": r.metric, "baseline": r.baseline, "run": r.run, "verdict": r.verdict,
                                "direction": r.entry.direction, "slack": r.entry.slack()} for r in rows], indent=2))
    else:
        from armstone.cli_views import check_table

        check_table(folder.dir, baseline, rows)
    if any(r.failed for r in rows):
        raise _Exit(3)


@metrics_app.command("baseline")
def metrics_baseline(
    run: RunArg,
    write: Annotated[Path, typer.Option("--write", help="baseline file to write or update")],
    rel_tol: Annotated[float, typer.Option("--rel-tol", help="relative tolerance of new entries")] = 0.1,
    only: Annotated[list[str], typer.Option("--only", help="glob of metric names to include (repeatable)")] = [],
    runs_dir: RunsOpt = None,
) -> None:
    """Write a run's metrics as a baseline (a deliberate step; CI never does it)."""
    from armstone.pipeline.metrics import flatten, write_baseline
    from armstone.pipeline.runs import find_run

    folder = find_run(run, runs_dir)
    b = write_baseline(flatten(folder.metrics()), write, folder.status().get("pipeline"), rel_tol, only or None)
    typer.echo(f"wrote {len(b.metrics)} metric(s) from {folder.dir} to {write}")


@app.command("report")
def report_cmd(run: Annotated[str, typer.Argument(help="run folder, pipeline name, or latest")],
               open_: Annotated[bool, typer.Option("--open", help="print the HTML path (and open it if a browser is around)")] = False,
               runs_dir: RunsOpt = None, store: StoreOpt = None) -> None:
    """Find the HTML report of a run."""
    from armstone.pipeline.runs import find_run

    folder = find_run(run, runs_dir)
    own = folder.dir / "report.html"  # the run's copy, headed by its date, command line and overrides
    if own.is_file():
        typer.echo(str(own))
        if open_:
            import webbrowser

            webbrowser.open(own.as_uri())
        return
    status = folder.status()
    reports = [d for d in status.get("decisions", []) if d["kind"] == "report"]
    if not reports:
        _fail(1, f"run {folder.dir} has no report stage")
    s = _store(store)
    art = s.lookup(reports[-1]["key"])
    if art is None:
        _fail(1, f"the report artifact {reports[-1]['key'][:12]} of {folder.dir} is not in the store {s.root}")
    html = art.path("report.html")
    typer.echo(str(html))
    if open_:
        import webbrowser

        webbrowser.open(html.as_uri())


@app.command("init")
def init_cmd(
    directory: Annotated[Path, typer.Argument(help="folder to make the project in (made if missing)")],
    force: Annotated[bool, typer.Option("--force", help="replace files that already exist there")] = False,
) -> None:
    """Start a project: copy armstone's pipelines, configs and tasks into DIRECTORY."""
    from armstone.pipeline.project import init_project

    try:
        copied = init_project(directory, force=force)
    except FileExistsError as exc:
        raise InputError(str(exc), file=str(directory)) from exc
    except FileNotFoundError as exc:
        raise InputError(str(exc)) from exc
    typer.echo(f"wrote {len(copied)} files to {directory}/ (pipelines/, configs/, tasks/)")
    typer.echo(f"next: cd {directory} && armstone pipeline run smoke")


def _register_sweep() -> None:
    try:
        from armstone.pipeline.sweep_cli import register
    except ImportError:
        return
    from armstone.stages import registry

    register(app, registry)


_register_sweep()


def main(argv: list[str] | None = None) -> int:
    """Entry point: returns the exit code (and ``sys.exit``s with it when run as a script)."""
    from armstone.pipeline.errors import ConfigError, MetricRegression, StageFailed, StoreError

    global _FREEZE_AFTER_LOAD, _COLLECTOR_PAUSED_BY_MAIN
    code = 0
    args = list(sys.argv[1:] if argv is None else argv)
    if argv is None:  # the command line's own process
        _FREEZE_AFTER_LOAD = True
        if args[:1] == ["pipeline"]:
            import gc

            if gc.isenabled():
                gc.disable()
                _COLLECTOR_PAUSED_BY_MAIN = True
    if len(args) >= 2 and args[0] == "sweep" and args[1] not in ("run", "status", "--help", "-h"):
        args.insert(1, "run")  # `armstone sweep PIPELINE --axis ...` is `armstone sweep run ...`
    try:
        rv = _app_for(args)(args=args, standalone_mode=False)
        if isinstance(rv, int):
            code = rv
    except _Exit as e:
        code = e.code
    except ConfigError as e:
        for p in e.problems:
            typer.echo(p.located(), err=True)
        code = 2
    except InputError as e:
        typer.echo(e.located(), err=True)
        code = 2
    except StageFailed as e:
        typer.echo(f"error: {e}", err=True)
        if isinstance(e.cause, InputError):
            code = 2
        else:
            code = 1
    except MetricRegression as e:
        typer.echo(str(e), err=True)
        code = 3
    except StoreError as e:
        typer.echo(f"error: {e}", err=True)
        code = 2
    except ArmstoneError as e:
        typer.echo(f"error: {e}", err=True)
        code = 1
    except KeyboardInterrupt:
        typer.echo("interrupted: finished stages and units are saved; run again to resume", err=True)
        code = 130
    except typer.Exit as e:
        code = e.exit_code
    except OSError as e:  # the file system refused something outside the store's own checks
        from armstone.pipeline.fsutil import describe_os_error

        typer.echo(f"error: {describe_os_error(e, 'armstone ' + ' '.join(args[:2]))}", err=True)
        code = 2
    except Exception as e:  # click usage errors (an unknown option, a missing argument)
        usage, abort = _click_errors()
        if isinstance(e, usage):
            e.show()
            code = 2
        elif isinstance(e, abort):
            code = 130
        else:
            raise
    if _COLLECTOR_PAUSED_BY_MAIN:  # the command ended before it loaded (--help, a usage error)
        import gc

        _COLLECTOR_PAUSED_BY_MAIN = False
        gc.enable()
    if argv is None:
        _mute_exit_prints()
        sys.exit(code)
    return code


def _app_for(args: list[str]) -> typer.Typer:
    """The app that parses ``args``: for ``armstone pipeline ...``, the same root holding only the
    pipeline group, since typer builds every command's parameters before parsing (a warm smoke
    no-op: 24 M instructions for the other groups' commands, valgrind cachegrind). The group's
    usage lines, help and errors are those of the full app: they name only the group's path."""
    if args[:1] != ["pipeline"]:
        return app
    root = typer.Typer(**_ROOT)
    root.callback(invoke_without_command=True)(_main)
    root.add_typer(pipeline_app, name="pipeline")
    return root


def _click_errors() -> tuple[tuple[type, ...], tuple[type, ...]]:
    """Usage-error and abort classes of click and of the copy of click that typer >= 0.24 vendors."""
    import importlib

    usage: list[type] = []
    abort: list[type] = [typer.Abort]
    for name in ("typer._click.exceptions", "click.exceptions"):
        try:
            mod = importlib.import_module(name)
        except ImportError:
            continue
        usage.extend(c for c in (getattr(mod, "ClickException", None),) if c is not None)
        abort.extend(c for c in (getattr(mod, "Abort", None),) if c is not None)
    return tuple(usage), tuple(abort)


def _mute_exit_prints() -> None:
    """pybullet's C code prints its build time when the interpreter exits; keep that off stdout."""
    if "pybullet" not in sys.modules:
        return
    import os

    sys.stdout.flush()
    os.dup2(os.open(os.devnull, os.O_WRONLY), 1)
