"""The smoke pipeline end to end, as CI and a new user run it: every real stage, its metrics held
against the committed baseline, then the cache behaviour of a real pipeline."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
BASELINE = ROOT / "tests" / "baselines" / "smoke.yaml"


def _armstone(args: list[str], cwd: Path, timeout: float = 900) -> subprocess.CompletedProcess[str]:
    env = {k: v for k, v in os.environ.items() if not k.startswith("ARMSTONE_")}
    return subprocess.run([sys.executable, "-m", "armstone", *args], cwd=cwd, env=env, text=True,
                          capture_output=True, timeout=timeout)


@pytest.fixture(scope="module")
def smoke_run(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, Path]:
    work = tmp_path_factory.mktemp("smoke")
    r = _armstone(["pipeline", "run", str(ROOT / "pipelines" / "smoke.yaml")], work)
    assert r.returncode == 0, r.stdout[-3000:] + r.stderr[-3000:]
    (run,) = list((work / "runs" / "smoke").iterdir())
    return work, run


@pytest.mark.slow
def test_smoke_metrics_hold_against_the_baseline(smoke_run: tuple[Path, Path]) -> None:
    work, run = smoke_run
    r = _armstone(["metrics", "check", str(run), "--baseline", str(BASELINE)], work)
    assert r.returncode == 0, r.stdout + r.stderr


@pytest.mark.slow
def test_smoke_warm_rerun_is_all_cached_and_status_is_clean(smoke_run: tuple[Path, Path]) -> None:
    work, _ = smoke_run
    r = _armstone(["pipeline", "run", str(ROOT / "pipelines" / "smoke.yaml")], work)
    assert r.returncode == 0
    assert r.stdout.count("  cached  ") == 9 and "  run     " not in r.stdout
    assert _armstone(["pipeline", "status", str(ROOT / "pipelines" / "smoke.yaml")], work).returncode == 0


@pytest.mark.slow
def test_changing_one_mpc_weight_reruns_only_simulate_evaluate_report(smoke_run: tuple[Path, Path]) -> None:
    work, _ = smoke_run
    r = _armstone(["pipeline", "run", str(ROOT / "pipelines" / "smoke.yaml"), "--dry-run",
                   "--set", "simulate.mpc.ee_position_weight=200"], work)
    assert r.returncode == 0
    would = [ln.split()[2] for ln in r.stdout.splitlines() if ln.strip().startswith("would run")]
    assert would == ["simulate", "evaluate", "report"]
    assert "config key mpc.ee_position_weight changed (250.0 -> 200.0)" in r.stdout


@pytest.mark.slow
def test_report_command_finds_the_html(smoke_run: tuple[Path, Path]) -> None:
    work, run = smoke_run
    r = _armstone(["report", str(run), "--open"], work)
    assert r.returncode == 0, r.stderr
    html = Path(r.stdout.strip().splitlines()[-1])
    assert html.name == "report.html" and html.is_file() and "Table I" in html.read_text()


def _data_files(store: Path, key: str) -> dict[str, str]:
    """sha256 of every data file of an artifact (not its manifest, not its wall-clock sidecars)."""
    import hashlib

    from armstone.pipeline.artifact import is_timing_file

    d = store / "artifacts" / key
    return {rel: hashlib.sha256(p.read_bytes()).hexdigest() for p in sorted(d.rglob("*"))
            if p.is_file() and (rel := p.relative_to(d).as_posix()) != "manifest.json" and not is_timing_file(rel)}


@pytest.mark.slow
def test_a_run_killed_mid_simulate_resumes_to_the_same_data_files(smoke_run: tuple[Path, Path],
                                                                  tmp_path: Path) -> None:
    """SIGKILL the CLI after simulate checkpointed layer 0; the resumed run's simulate, evaluate and
    report artifacts hold the same bytes as the uninterrupted run's, and its metrics keep layer 0's
    wall-clock figures."""
    import json
    import shutil
    import signal
    import time

    work, _ = smoke_run
    smoke = str(ROOT / "pipelines" / "smoke.yaml")
    status = json.loads(_armstone(["pipeline", "status", smoke, "--json"], work).stdout)
    keys = {d["stage"]: d["key"] for d in status}
    copy = tmp_path / "copy"
    shutil.copytree(work / ".armstone", copy / ".armstone")
    for stage in ("simulate", "evaluate", "report"):
        shutil.rmtree(copy / ".armstone" / "artifacts" / keys[stage])
    env = {k: v for k, v in os.environ.items() if not k.startswith("ARMSTONE_")}
    proc = subprocess.Popen([sys.executable, "-m", "armstone", "pipeline", "run", smoke], cwd=copy, env=env,
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    layer0 = copy / ".armstone" / "units" / keys["simulate"] / "layer0" / "unit.json"
    t0 = time.monotonic()
    while not layer0.is_file() and proc.poll() is None and time.monotonic() - t0 < 600:
        time.sleep(0.2)
    os.kill(proc.pid, signal.SIGKILL)
    proc.wait(timeout=60)
    assert layer0.is_file(), "simulate never checkpointed layer 0"
    assert not (copy / ".armstone" / "artifacts" / keys["simulate"]).exists(), "the run finished before the kill"

    r = _armstone(["pipeline", "run", smoke], copy)
    assert r.returncode == 0, r.stdout[-3000:] + r.stderr[-3000:]
    assert "resuming simulate: 1 unit(s) already done (layer0)" in r.stdout
    for stage in ("simulate", "evaluate", "report"):
        a, b = _data_files(work / ".armstone", keys[stage]), _data_files(copy / ".armstone", keys[stage])
        assert a.keys() == b.keys(), stage
        assert a == b, (stage, [k for k in a if a[k] != b[k]])
    run = sorted((copy / "runs" / "smoke").iterdir())[-1]  # the resumed run (the killed one is older)
    metrics = json.loads((run / "metrics.json").read_text())["simulate"]
    assert metrics["layer0.wall_s"] > 0 and metrics["layer0.solve_time_median_ms"] > 0
    assert metrics["layer1.wall_s"] > 0


CHROMIUM = Path("/usr/bin/chromium")


@pytest.mark.slow
def test_the_report_renders_in_chromium_offline_with_no_console_error(smoke_run: tuple[Path, Path]) -> None:
    """The report is a web page: headless Chromium (Debian's, installed by scripts/setup.sh) renders it
    with every figure, requests nothing but its own files, and logs no console error."""
    from playwright.sync_api import sync_playwright

    assert CHROMIUM.is_file(), "Debian's chromium is missing: scripts/setup.sh installs it for this test"
    work, run = smoke_run
    r = _armstone(["report", str(run), "--open"], work)
    html = Path(r.stdout.strip().splitlines()[-1])
    requests: list[str] = []
    problems: list[str] = []
    with sync_playwright() as p:
        browser = p.chromium.launch(executable_path=str(CHROMIUM), args=[
            "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run", "--disable-background-networking",
            "--disable-component-update", "--disable-sync"])
        try:
            page = browser.new_page()
            page.on("request", lambda req: requests.append(req.url))
            page.on("console", lambda m: problems.append(f"console {m.type}: {m.text}") if m.type in ("error", "warning") else None)
            page.on("pageerror", lambda e: problems.append(f"page error: {e}"))
            page.goto(html.as_uri())
            page.wait_for_load_state("networkidle")
            headings = page.eval_on_selector_all("h2", "els => els.map(e => e.textContent)")
            images = page.eval_on_selector_all("img", "els => els.map(e => [e.getAttribute('src'), e.complete && e.naturalWidth > 0])")
            tables = page.eval_on_selector_all("table", "els => els.length")
            page.goto(html.with_name("timings.html").as_uri())  # the wall-clock page beside it
            page.wait_for_load_state("networkidle")
            timing_images = page.eval_on_selector_all("img", "els => els.map(e => e.complete && e.naturalWidth > 0)")
        finally:
            browser.close()
    assert timing_images and all(timing_images), timing_images
    assert problems == []
    assert requests and all(u.startswith(("file://", "data:")) for u in requests), requests
    assert any("Table I" in h for h in headings) and tables >= 3
    assert images and all(ok for _, ok in images), images
