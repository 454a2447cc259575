"""Sweeps on the local pool and on a real local Ray cluster: sharing, resume, lost workers."""

from __future__ import annotations

import csv
import json
from pathlib import Path

import pytest
from helpers import cli, make_project


def _points(proj: Path) -> list[dict]:
    (folder,) = list((proj / "runs" / "sweeps").iterdir())
    return [json.loads(p.read_text()) for p in sorted((folder / "points").glob("*.json"))]


def _metrics(proj: Path) -> dict[str, dict]:
    return {json.dumps(p["values"], sort_keys=True): p["metrics"] for p in _points(proj)}


AXES = ["--axis", "total.scale=1,2", "--axis", "seed=0:2"]


def test_local_sweep_shares_stages_and_writes_results(tmp_path: Path) -> None:
    proj = make_project(tmp_path)
    r = cli(["sweep", "demo", *AXES], proj)
    assert r.returncode == 0, r.stderr
    assert "4 point(s), 6 unique stage run(s), 0 already in the store" in r.stdout
    assert "(6/6 stage runs)" in r.stdout  # not a terminal: a plain line for each finished run
    assert all(p["state"] == "done" for p in _points(proj))
    (folder,) = list((proj / "runs" / "sweeps").iterdir())
    rows = list(csv.DictReader((folder / "results.csv").open()))
    assert len(rows) == 4 and {"total.scale", "seed", "total.total"} <= set(rows[0])
    summary = list(csv.DictReader((folder / "summary.csv").open()))
    assert {r["n"] for r in summary} == {"2"} and (folder / "plot.png").stat().st_size > 1000
    for p in _points(proj):
        assert p["metrics"]["total"]["total"] == pytest.approx(p["values"]["total.scale"] * p["metrics"]["source"]["total"])
    st = cli(["sweep", "status", "demo", *AXES], proj)
    assert st.returncode == 0 and "4 done, 0 failed, 0 pending" in st.stdout


def test_resume_runs_only_the_missing_points(tmp_path: Path) -> None:
    proj = make_project(tmp_path)
    assert cli(["sweep", "demo", "--axis", "total.scale=1,2", "--axis", "seed=0:1"], proj).returncode == 0
    r = cli(["sweep", "demo", *AXES], proj)
    assert r.returncode == 0
    assert "6 unique stage run(s), 3 already in the store" in r.stdout


def test_a_failing_point_does_not_stop_the_others(tmp_path: Path) -> None:
    proj = make_project(tmp_path)
    r = cli(["sweep", "demo", "--axis", "total.fail=false,true"], proj)
    assert r.returncode == 1
    states = sorted(p["state"] for p in _points(proj))
    assert states == ["done", "failed"]
    assert "failed point 1" in r.stderr + r.stdout and "demo failure requested" in r.stderr + r.stdout


def test_local_worker_killed_mid_point_is_retried(tmp_path: Path) -> None:
    proj = make_project(tmp_path)
    marker = tmp_path / "died"
    r = cli(["sweep", "demo", "--axis", "total.scale=1,2", "--set", f"source.die_once={marker}"], proj)
    assert r.returncode == 0, r.stderr
    assert marker.exists() and all(p["state"] == "done" for p in _points(proj))


@pytest.mark.slow
def test_ray_sweep_matches_local_and_survives_a_killed_worker(tmp_path: Path) -> None:
    local = make_project(tmp_path / "local")
    assert cli(["sweep", "demo", *AXES], local).returncode == 0
    ray_proj = make_project(tmp_path / "ray")
    marker = tmp_path / "died"
    r = cli(["sweep", "demo", *AXES, "--set", f"source.die_once={marker}", "--executor", "ray", "--workers", "2"],
            ray_proj, timeout=300)
    assert r.returncode == 0, r.stderr
    assert marker.exists()
    want = _metrics(local)
    got = _metrics(ray_proj)
    assert got.keys() == want.keys()
    for k in want:
        assert got[k]["total"] == want[k]["total"]
        assert got[k]["source"]["total"] == want[k]["source"]["total"]


@pytest.mark.slow
def test_smoke_pipeline_sweep_through_ray_matches_the_local_executor(tmp_path: Path) -> None:
    """The issue's test: a 2 x 2 sweep of the real smoke pipeline (one layer a point, to stay short)."""
    root = Path(__file__).resolve().parents[2]
    args = ["sweep", str(root / "pipelines" / "smoke.yaml"), "--axis", "simulate.mpc.mode=hybrid,quadratic",
            "--axis", "seed=0:2", "--set", "simulate.layers=[0]"]
    local, ray_dir = tmp_path / "local", tmp_path / "ray"
    local.mkdir()
    ray_dir.mkdir()
    r = cli(args, local, timeout=900)
    assert r.returncode == 0, r.stdout[-2000:] + r.stderr[-2000:]
    r = cli([*args, "--executor", "ray"], ray_dir, timeout=900)
    assert r.returncode == 0, r.stdout[-2000:] + r.stderr[-2000:]
    want, got = _metrics(local), _metrics(ray_dir)
    assert got.keys() == want.keys() and len(want) == 4
    for k in want:
        untimed = lambda m: {n: v for n, v in m.items() if "time" not in n}  # noqa: E731 (wall clock differs)
        assert untimed(got[k]["evaluate"]) == untimed(want[k]["evaluate"])
        assert got[k]["plan"]["layer0.path_length"] == want[k]["plan"]["layer0.path_length"]
        assert got[k]["simulate"]["layer0.ee_mean_mm"] == want[k]["simulate"]["layer0.ee_mean_mm"]


REPO = Path(__file__).resolve().parents[2]


@pytest.mark.parametrize("sweep_file", sorted((REPO / "sweeps").glob("*.yaml")), ids=lambda p: p.name)
def test_every_shipped_sweep_file_gives_valid_points(sweep_file: Path, tmp_path: Path, inproc) -> None:
    """Each point's overrides name real keys of its pipeline (a dry run resolves and validates them)."""
    from armstone.pipeline.sweep import load_sweep_file

    sweep = load_sweep_file(sweep_file)
    assert len(sweep.points) > 1
    for i in range(len(sweep.points)):
        sets = [a for o in sweep.overrides(i) for a in ("--set", o)]
        code, out, err = inproc(["pipeline", "run", sweep.pipeline, *sets, "--dry-run", "--store", str(tmp_path / "s"),
                                 "--runs-dir", str(tmp_path / "r")], REPO)
        assert code == 0, (sweep_file.name, sweep.overrides(i), err)
    assert not (tmp_path / "s" / "artifacts").exists() or not any((tmp_path / "s" / "artifacts").iterdir())


def test_a_worker_refuses_a_stage_whose_files_changed_after_the_sweep_planned_it(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """The driver looks for the key it planned; a worker must not write another one in its place."""
    from armstone.errors import ArmstoneError
    from armstone.pipeline.runner import pipeline_keys
    from armstone.pipeline.spec import load_pipeline
    from armstone.pipeline.sweep_run import run_stage_task
    from armstone.stages import registry

    monkeypatch.setenv("ARMSTONE_PLUGINS", "demo_stages")
    proj = make_project(tmp_path / "proj")
    monkeypatch.chdir(proj)
    path = proj / "pipelines" / "demo.yaml"
    planned = pipeline_keys(load_pipeline(path, registry(), []))[0]["source"]
    req = {"pipeline": str(path), "overrides": [], "stage": "source", "stage_key": planned, "store": str(tmp_path / "s")}
    (proj / "configs" / "source.yaml").write_text("n: 5\noffset_m: 3 cm\n")  # edited mid-sweep
    with pytest.raises(ArmstoneError, match="changed since the sweep started"):
        run_stage_task(req)
    assert not (tmp_path / "s" / "artifacts").exists() or not any((tmp_path / "s" / "artifacts").iterdir())
    (proj / "configs" / "source.yaml").write_text("n: 4\noffset_m: 3 cm\n")
    assert run_stage_task(req)["key"] == planned


def test_a_sweep_file_can_plot_metrics_against_an_axis_a_line_per_series(tmp_path: Path) -> None:
    sweep = ("pipeline: demo\nproduct:\n  total.scale: [1, 2, 4]\n  source.offset_m: [0.0, 0.5]\n"
             "plot:\n  x: total.scale\n  series: source.offset_m\n  metrics: [total.total]\n")
    proj = make_project(tmp_path, files={"sweeps/lines.yaml": sweep})
    r = cli(["sweep", "sweeps/lines.yaml"], proj)
    assert r.returncode == 0, r.stderr
    png = proj / "runs" / "sweeps" / "lines" / "plot.png"
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and png.stat().st_size > 5000
    (proj / "sweeps" / "bad.yaml").write_text(sweep.replace("series: source.offset_m", "series: source.offset"))
    r = cli(["sweep", "sweeps/bad.yaml"], proj)
    assert r.returncode == 2 and "sweeps/bad.yaml:7: plot.series 'source.offset' is not an axis" in r.stderr
