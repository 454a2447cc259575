"""Stage ``report``: one static HTML page per run of a pipeline, readable offline.

Reads every evaluation wired to it (and, for provenance, the simulations, task and planning
artifacts) and writes ``report.html`` with its figures under ``fig/``: Table I beside the
paper's numbers, the paper's findings checked, Fig. 6 (base paths and regions per layer), Fig. 7
(close-up of the traced path), Fig. 9 (EE error over time), the printed result from above and
from the side, solve and planning times, and the key and config behind every number. Runs are
labelled by what their simulation's config says (MPC mode, localisation, and where runs differ in
them the print clearance, the extruder's flow and the retiming); evaluations of the same mode,
localisation, variant and task on disjoint layers join into one run (bowtie-compare's hybrid
layers 1-3 and 4-5). ``report.json`` holds the comparison and findings as data. Wall-clock times
(solve and planning) are on ``timings.html`` with their figures under ``timings/``, apart from the
results: every other file is the same for the same results.
"""

from typing import Any

from pydantic import Field

from armstone.pipeline.stage import InputSpec, StageConfig, StageContext, StageDef
from armstone.pipeline.units import Metres, Seconds

_MODE_ORDER = {"quadratic": 0, "barrier": 1, "hybrid": 2}
_LOC_ORDER = {"external": 0, "odometry": 1, "slam": 2}


class ReportConfig(StageConfig):
    """How the report looks; nothing here changes a number it shows."""

    title: str | None = Field(None, description="page title; default 'armstone report: <task name>'")
    dpi: int = Field(110, ge=30, le=600, description="resolution of the PNG figures (chosen here: sharp on a laptop, "
                     "about 100 kB a figure)")
    closeup_size_m: Metres = Field(0.12, gt=0, description="side of the Fig. 7 window, m (chosen here: about twelve "
                                   "of the paper's 1 cm infill lines)")
    closeup_layer: int | None = Field(None, ge=0, description="0-based layer of the Fig. 7 close-up; default the "
                                      "first layer of each run")
    closeup_center_m: list[float] | None = Field(None, min_length=2, max_length=2, description="x, y of the Fig. 7 "
                                                 "window centre, m; default the narrowest executed line spacing")
    disagree_pct: float = Field(25.0, gt=0, description="a Table I number further than this from the paper's is "
                                "listed as a disagreement, % (chosen here: beyond run-to-run spread of the paper's "
                                "own layers, whose means vary by up to a factor of three)")
    bin_s: Seconds = Field(5.0, gt=0, description="time bins of Fig. 9, s (chosen here: 15 cm of path at 3 cm/s)")
    anomaly_factor: float = Field(2.0, gt=1, description="a layer whose base deviation or EE error is this many "
                                  "times the median of its run's other layers is listed as an anomaly (chosen here: "
                                  "the paper's own layers vary by up to a factor of three in Table I's mean, so 2x "
                                  "above the median of the rest flags a layer worth a look without flagging every run)")


def _layer_view(art, L: int, info: dict[str, Any], sim_key: str | None, timings: dict[str, float]):
    from armstone.evaluate.files import LayerEvaluationFiles
    from armstone.viz.report_data import LayerView

    files = LayerEvaluationFiles.load(art.checked_dir(), L, what=f"evaluation {art.key[:12]}")
    return LayerView.from_files(files, L, dict(info["metrics"]), dict(timings), art.key, sim_key, dict(info["status"]))


def build_runs(evaluations, simulations) -> list:
    """One :class:`~armstone.viz.report_data.RunView` per (mode, localisation, variant, task), in paper order.

    The variant is what the simulations' configs say beyond mode and localisation (the print clearance
    on or off, the extruder's flow, the retiming, Eq. 8's region form, the seed:
    :mod:`armstone.viz.run_variants`), named in the label
    where the runs differ in it or it is not the default. Evaluations sharing mode, localisation,
    variant and task on disjoint layers join; overlapping ones stay apart and get their evaluation's
    short key in the label.
    """
    from armstone.evaluate.files import EvaluationDoc
    from armstone.viz.mpl import run_colour
    from armstone.viz.report_data import RunView
    from armstone.viz.run_variants import run_facets, variant_labels

    sims = {a.key: a for a in simulations}
    groups: dict[tuple[str, str, str, str], list[RunView]] = {}
    arts = sorted(evaluations, key=lambda a: a.key)
    stored_docs = [EvaluationDoc.load(art.checked_dir(), what=f"evaluation {art.key[:12]}") for art in arts]
    found = [sims.get(s.doc["simulate"]["key"]) for s in stored_docs]
    variants = variant_labels([run_facets(sim.config) if sim is not None else None for sim in found])
    for art, stored, sim, variant in zip(arts, stored_docs, found, variants):
        doc, walls = stored.doc, stored.timings["layers"]
        lab = doc["labels"]
        sim_key = doc["simulate"]["key"]
        layers = {int(L): _layer_view(art, int(L), info, sim_key, walls.get(L, {}))
                  for L, info in sorted(doc["layers"].items(), key=lambda kv: int(kv[0]))}
        run = RunView(
            label=f"{lab['mode']} / {lab['localisation']}" + (f", {variant}" if variant else ""),
            mode=lab["mode"], localisation=lab["localisation"],
            eval_keys=[art.key], sim_keys=[sim_key], task_keys=[doc["task"]["key"]],
            error_sources=list(lab.get("error_sources", [])), region_frame=doc.get("region_frame", "world"),
            delay=str(lab.get("delay", "none recorded")),
            layers=layers, summary=dict(doc.get("summary", {})),
            sim_configs=[sim.config if sim is not None else {"note": "simulation artifact not wired to the report"}],
            eval_configs=[art.config],
        )
        bucket = groups.setdefault((run.mode, run.localisation, variant, doc["task"]["key"]), [])
        target = next((r for r in bucket if not set(r.layers) & set(layers)), None)
        if target is None:
            bucket.append(run)
            continue
        target.layers = dict(sorted({**target.layers, **layers}.items()))
        target.eval_keys += run.eval_keys
        target.sim_keys += run.sim_keys
        target.sim_configs += run.sim_configs
        target.eval_configs += run.eval_configs
        target.error_sources = sorted(set(target.error_sources) | set(run.error_sources))
        target.summary = {}
    runs = [r for bucket in groups.values() for r in bucket]
    for bucket in groups.values():
        if len(bucket) > 1:
            for r in bucket:
                r.label += f" #{r.eval_keys[0][:6]}"
    runs.sort(key=lambda r: (_LOC_ORDER.get(r.localisation, 9), _MODE_ORDER.get(r.mode, 9), min(r.layers, default=0),
                             r.eval_keys[0]))
    by = "localisation" if len({r.localisation for r in runs}) > 1 and len({r.mode for r in runs}) == 1 else "mode"
    used: set[str] = set()
    for k, r in enumerate(runs):
        c = run_colour(r.mode, r.localisation, k, by=by)
        r.colour = c if c not in used else run_colour("", "", k + len(runs))
        used.add(r.colour)
    return runs


def run(ctx: StageContext[ReportConfig]) -> dict[str, float]:
    import numpy as np

    from armstone.errors import InputError
    from armstone.evaluate.paper import check_claims, table1_comparison
    from armstone.task.print_task import PrintTask
    from armstone.viz.report_build import ReportSettings, build_report, measured_rows
    from armstone.viz.report_data import TaskView, UpstreamView

    cfg = ctx.config
    evaluations = list(ctx.input_list("evaluations"))
    if not evaluations:
        raise InputError("the report needs at least one evaluation", key="evaluations")
    runs = build_runs(evaluations, ctx.input_list("simulations"))
    tasks = {a.key: a for a in ctx.input_list("task")}
    task_view = None
    task_key = next((k for r in runs for k in r.task_keys if k in tasks), None)
    if task_key is not None:
        task = PrintTask.load_dir(tasks[task_key].checked_dir())
        task_view = TaskView(task.name, task_key, {lay.index: lay.xyz_m[::4, :2] for lay in task.layers},
                             {lay.index: float(np.median(lay.xyz_m[:, 2])) for lay in task.layers},
                             task.bead_width_m, task.layer_height_m)
    name = task_view.name if task_view is not None else "task " + runs[0].task_keys[0][:12]
    upstream = [UpstreamView(a.stage, a.key, a.config, {k: v for k, v in a.metrics.items() if k not in a.timings},
                             dict(a.timings))
                for slot in ("task", "tcpp", "smooth", "regions") for a in ctx.input_list(slot)]
    settings = ReportSettings(
        title=cfg.title or f"armstone report: {name}", dpi=cfg.dpi, closeup_size_m=cfg.closeup_size_m,
        closeup_layer=cfg.closeup_layer,
        closeup_center_m=tuple(cfg.closeup_center_m) if cfg.closeup_center_m else None,
        disagree_pct=cfg.disagree_pct, bin_s=cfg.bin_s, anomaly_factor=cfg.anomaly_factor)
    sims = ctx.input_list("simulations")
    sim_metrics = {a.key: {k: v for k, v in a.metrics.items() if k not in a.timings} for a in sims}
    result = build_report(runs, task_view, upstream, ctx.out.path, settings, cfg.model_dump(mode="json"), sim_metrics,
                          {a.key: dict(a.timings) for a in sims})
    rows = measured_rows(runs)
    ctx.out.save_json("report.json", {
        "format": "armstone.report/1",
        "runs": [{"label": r.label, "mode": r.mode, "localisation": r.localisation, "layers": sorted(r.layers),
                  "evaluations": r.eval_keys, "simulations": r.sim_keys} for r in runs],
        "table1": table1_comparison(rows),
        "findings": [f.__dict__ for f in check_claims(rows)],
        "figures": result.figures,
    })
    ctx.log.info("report.html written with %d figures (`armstone report RUN` prints its path)", len(result.figures))
    return result.metrics


STAGE = StageDef(
    name="report",
    version="8",  # 8: run labels also name Eq. 8's region form and the seed where runs differ in them (issue 13); 7: run labels name the print clearance, the extruder's flow and the retiming where runs differ in them (issue 17); 6: clearance to the print section, penetration anomalies, bead width (issue 17); 5: the faults table (issue 18); 4: anomalies list, planning figure on log panels, 3D view of the bead (issue 19)
    config=ReportConfig,
    run=run,
    inputs={
        "evaluations": InputSpec("evaluate", many=True, doc="every evaluation to show (one per simulated run)"),
        "simulations": InputSpec("simulate", many=True, optional=True, doc="the simulations behind them (configs)"),
        "task": InputSpec("slice", many=True, optional=True, doc="the print task (design paths in the figures)"),
        "tcpp": InputSpec("tcpp", many=True, optional=True, doc="base-path planning (times, provenance)"),
        "smooth": InputSpec("smooth", many=True, optional=True, doc="base reference (provenance)"),
        "regions": InputSpec("regions", many=True, optional=True, doc="feasible regions (provenance)"),
    },
    doc=__doc__,
)
