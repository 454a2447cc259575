"""The CLI's inspection commands: stages, artifacts, metrics check/diff/baseline, gc."""

from __future__ import annotations

import json
from pathlib import Path

from helpers import make_project


def test_stages_lists_schema_defaults_units_and_docs(tmp_path: Path, inproc) -> None:
    code, out, _ = inproc(["stages", "demo_source", "--json"], tmp_path)
    assert code == 0
    (doc,) = json.loads(out)
    keys = {k["key"]: k for k in doc["config"]}
    assert keys["offset_m"]["unit"] == "m" and keys["offset_m"]["default"] == 0.0
    assert keys["data_file"]["type"] == "optional file"
    assert keys["units"]["doc"] == "units of work"
    code, out, _ = inproc(["stages"], tmp_path)
    assert code == 0 and "demo_sum (version 1)" in out and "inputs: source: demo_source" in out


def test_artifacts_ls_show_and_gc(tmp_path: Path, inproc) -> None:
    proj = make_project(tmp_path)
    inproc(["pipeline", "run", "demo"], proj)
    code, out, _ = inproc(["artifacts", "ls", "--json"], proj)
    arts = json.loads(out)
    assert code == 0 and {a["stage"] for a in arts} == {"demo_source", "demo_sum"}
    key = next(a["key"] for a in arts if a["stage"] == "demo_sum")
    code, out, _ = inproc(["artifacts", "show", key[:10]], proj)
    manifest = json.loads(out)
    assert manifest["key"] == key and "total.json" in manifest["files"] and manifest["config"] == {"scale": 2.0, "fail": False}
    inproc(["pipeline", "run", "demo", "--set", "total.scale=5"], proj)
    code, out, _ = inproc(["artifacts", "gc", "--dry-run"], proj)
    assert f"would remove artifacts/{key}" in out
    code, out, _ = inproc(["artifacts", "gc"], proj)
    assert code == 0 and not (proj / ".armstone" / "artifacts" / key).exists()
    code, out, _ = inproc(["pipeline", "status", "demo", "--set", "total.scale=5"], proj)
    assert code == 0


def test_metrics_check_exits_3_on_regression_and_diff_shows_both(tmp_path: Path, inproc) -> None:
    proj = make_project(tmp_path)
    inproc(["pipeline", "run", "demo"], proj)
    base = proj / "baseline.yaml"
    code, out, _ = inproc(["metrics", "baseline", "demo", "--write", str(base), "--only", "total.*"], proj)
    assert code == 0 and "wrote 1 metric" in out
    code, out, _ = inproc(["metrics", "check", "demo", "--baseline", str(base)], proj)
    assert code == 0 and "no regression" in out
    base.write_text(base.read_text().replace("rel_tolerance: 0.1", "rel_tolerance: 0.0"))
    inproc(["pipeline", "run", "demo", "--set", "total.scale=0.5"], proj)
    code, out, _ = inproc(["metrics", "check", "demo", "--baseline", str(base), "--json"], proj)
    rows = json.loads(out)
    total = next(r for r in rows if r["metric"] == "total.total")
    assert code == 3 and total["verdict"] == "regressed" and total["direction"] == "equal"
    runs = sorted((proj / "runs" / "demo").iterdir())
    code, out, _ = inproc(["metrics", "diff", str(runs[0]), str(runs[1]), "--json"], proj)
    diff = json.loads(out)
    assert code == 0 and diff["total.total"]["a"] == 4 * diff["total.total"]["b"]


def test_run_stage_helper_runs_and_caches(tmp_path: Path) -> None:
    import demo_stages

    from stage_runner import run_stage

    src = run_stage(demo_stages.SOURCE, {"units": 2, "n": 3}, {}, tmp_path)
    assert src.metrics["count"] == 6.0 and src.exists("u0/x.npz")
    tot = run_stage(demo_stages.SUM, {"scale": 2.0}, {"source": src}, tmp_path, store=None)
    assert tot.load_json("total.json")["total"] == 2 * src.load_json("summary.json")["sum"]
    again = run_stage(demo_stages.SOURCE, {"units": 2, "n": 3}, {}, tmp_path)
    assert again.key == src.key and again.manifest["ended"] == src.manifest["ended"]


def test_usage_errors_print_click_usage_and_exit_2_without_a_traceback(tmp_path: Path, inproc) -> None:
    proj = make_project(tmp_path)
    for args, says in ((["pipeline", "run", "demo", "--bogus"], "No such option: --bogus"),
                       (["pipeline", "run"], "Missing argument"),
                       (["nosuch"], "No such command 'nosuch'")):
        code, out, err = inproc(args, proj)
        assert code == 2, args
        assert says in out + err and "Traceback" not in out + err, args
    assert not (proj / ".armstone" / "artifacts").exists() or not any((proj / ".armstone" / "artifacts").iterdir())


def test_a_broken_requirement_exits_3_after_every_stage_ran_and_names_its_line(tmp_path: Path, inproc) -> None:
    pipeline = DEMO_REQUIRE.replace("REQ", '["total > 1000", "tot* >= 0"]')
    proj = make_project(tmp_path, pipeline=pipeline)
    code, _, err = inproc(["pipeline", "run", "demo"], proj)
    assert code == 3
    assert "pipelines/demo.yaml:11: total.require: total.total = " in err and "required > 1000" in err
    assert "tot* >= 0" not in err
    code, out, _ = inproc(["pipeline", "status", "demo"], proj)
    assert code == 0  # the result is stored: a requirement judges it, it does not undo it
    make_project(tmp_path, pipeline=DEMO_REQUIRE.replace("REQ", '["total >> 1"]'))
    code, _, err = inproc(["pipeline", "run", "demo"], proj)
    assert code == 2 and "pipelines/demo.yaml:11: total.require: a requirement is METRIC_GLOB OP NUMBER" in err
    make_project(tmp_path, pipeline=DEMO_REQUIRE.replace("REQ", '["total < 1000"]'))
    assert inproc(["pipeline", "run", "demo"], proj)[0] == 0


DEMO_REQUIRE = """\
name: demo
stages:
  source:
    uses: demo_source
    config: [configs/source.yaml, {units: 3}]
  total:
    uses: demo_sum
    inputs: {source: source}
    config: {scale: 2.0}
    require:
      REQ
"""


def _fake_run(runs: Path, name: str, metrics: dict) -> Path:
    d = runs / "p" / name
    d.mkdir(parents=True)
    (d / "status.json").write_text(json.dumps({"state": "done"}))
    (d / "metrics.json").write_text(json.dumps(metrics))
    return d


def test_metrics_diff_never_truncates_and_filters(tmp_path: Path, inproc) -> None:
    long = "layer0.base_deviation_from_the_reference_in_the_region_frame_p95_m"
    a = _fake_run(tmp_path / "runs", "a", {"evaluate": {long: 0.1, "layer0.ee_mean_mm": 1.0, "same": 2.0},
                                           "simulate": {"layer0.ee_mean_mm": 1.5}})
    b = _fake_run(tmp_path / "runs", "b", {"evaluate": {long: 0.2, "layer0.ee_mean_mm": 1.0, "same": 2.0},
                                           "simulate": {"layer0.ee_mean_mm": 1.25}})
    code, out, _ = inproc(["metrics", "diff", str(a), str(b)], tmp_path)  # stdout is not a terminal here
    assert code == 0 and f"evaluate.{long}" in out and "…" not in out
    code, out, _ = inproc(["metrics", "diff", str(a), str(b), "--changed"], tmp_path)
    assert f"evaluate.{long}" in out and "simulate.layer0.ee_mean_mm" in out
    assert "evaluate.same" not in out and "evaluate.layer0.ee_mean_mm" not in out
    code, out, _ = inproc(["metrics", "diff", str(a), str(b), "--only", "*ee_mean*", "--json"], tmp_path)
    assert set(json.loads(out)) == {"evaluate.layer0.ee_mean_mm", "simulate.layer0.ee_mean_mm"}
    code, out, _ = inproc(["metrics", "diff", str(a), str(b), "--only", "simulate.*", "--only", "*same",
                           "--changed", "--json"], tmp_path)
    assert set(json.loads(out)) == {"simulate.layer0.ee_mean_mm"}


def test_init_copies_a_starter_project_that_resolves(tmp_path: Path, inproc) -> None:
    code, out, _ = inproc(["init", "proj"], tmp_path)
    assert code == 0 and "wrote" in out
    proj = tmp_path / "proj"
    assert (proj / "pipelines" / "smoke.yaml").is_file() and (proj / "tasks" / "smoke.yaml").is_file()
    code, _, err = inproc(["init", "proj"], tmp_path)
    assert code == 2 and "--force" in err  # nothing is overwritten unasked
    code, out, _ = inproc(["pipeline", "show", "smoke"], proj)
    assert code == 0 and f"file: {proj / 'pipelines' / 'smoke.yaml'}" in out


def test_a_pipeline_alone_in_a_folder_finds_armstones_configs(tmp_path: Path, inproc) -> None:
    root = Path(__file__).resolve().parents[2]
    (tmp_path / "mine.yaml").write_text((root / "pipelines" / "smoke.yaml").read_text())
    code, out, err = inproc(["pipeline", "show", "mine.yaml"], tmp_path)
    assert code == 0, err
    assert "simulate:" in out


def test_live_is_announced_on_loopback_and_stopped(tmp_path: Path, inproc) -> None:
    from armstone.io.foxglove_live import live_context

    proj = make_project(tmp_path)
    code, out, _ = inproc(["pipeline", "run", "demo", "--live", "--live-port", "0"], proj)
    assert code == 0 and "live view: ws://127.0.0.1:" in out
    assert live_context() is None  # the server stops with the run
