"""Crash safety: SIGKILL mid-stage then resume; corrupted artifacts; two runs on one store."""

from __future__ import annotations

import json
import os
import signal
import time
from pathlib import Path

from helpers import cli, make_project, popen

SLOW = """\
name: demo
stages:
  source:
    uses: demo_source
    config: {units: 6, n: 3, unit_delay_s: 0.4}
  total:
    uses: demo_sum
    inputs: {source: source}
"""


def _artifact_bytes(store: Path) -> dict[str, dict[str, bytes]]:
    """Every artifact's data files by key (not the manifest, not the timing sidecars: they hold times)."""
    from armstone.pipeline.artifact import is_timing_file

    out = {}
    for d in sorted((store / "artifacts").iterdir()):
        out[d.name] = {rel: p.read_bytes() for p in sorted(d.rglob("*"))
                       if p.is_file() and (rel := p.relative_to(d).as_posix()) != "manifest.json"
                       and not is_timing_file(rel)}
    return out


def _wait_for_units(store: Path, n: int, timeout: float = 60) -> None:
    t0 = time.monotonic()
    while time.monotonic() - t0 < timeout:
        done = [p for p in (store / "units").glob("*/*") if (p / "unit.json").is_file()]
        if len(done) >= n:
            return
        time.sleep(0.05)
    raise AssertionError(f"{n} units never appeared")


def test_sigkill_mid_stage_then_resume_gives_the_same_keys_and_bytes(tmp_path: Path) -> None:
    ref = make_project(tmp_path / "ref", SLOW)
    assert cli(["pipeline", "run", "demo"], ref).returncode == 0

    proj = make_project(tmp_path / "killed", SLOW)
    proc = popen(["pipeline", "run", "demo"], proj)
    _wait_for_units(proj / ".armstone", 2)
    os.kill(proc.pid, signal.SIGKILL)
    proc.wait(timeout=30)
    assert not list((proj / ".armstone" / "artifacts").iterdir()), "a killed stage left an artifact"

    resumed = cli(["pipeline", "run", "demo"], proj)
    assert resumed.returncode == 0, resumed.stderr
    assert "resuming source:" in resumed.stdout
    assert _artifact_bytes(proj / ".armstone") == _artifact_bytes(ref / ".armstone")
    assert not list((proj / ".armstone" / "units").iterdir())
    # the reused units' wall-clock figures survive into the resumed run's metrics and the sidecar
    metrics = json.loads(sorted((proj / "runs" / "demo").iterdir())[-1].joinpath("metrics.json").read_text())
    walls = [metrics["source"][f"u{i}.wall_s"] for i in range(6)]
    assert all(0.3 < w < 30 for w in walls), walls
    (art,) = [d for d in (proj / ".armstone" / "artifacts").iterdir() if (d / "timings.json").exists()]
    assert json.loads((art / "timings.json").read_text())["unit_wall_s"] == walls


def test_corrupted_artifact_is_recomputed_with_a_warning(tmp_path: Path) -> None:
    proj = make_project(tmp_path)
    assert cli(["pipeline", "run", "demo"], proj).returncode == 0
    store = proj / ".armstone"
    before = _artifact_bytes(store)
    victim = next(p for p in (store / "artifacts").rglob("summary.json"))
    victim.write_text(victim.read_text().replace("1", "7", 1))
    again = cli(["pipeline", "run", "demo"], proj)
    assert again.returncode == 0
    assert "summary.json fails its xxh3_128 checksum" in again.stdout
    assert "run     source" in again.stdout and "cached  total" in again.stdout
    assert _artifact_bytes(store) == before


def test_damaged_checkpoint_unit_is_recomputed(tmp_path: Path) -> None:
    proj = make_project(tmp_path / "p", SLOW)
    proc = popen(["pipeline", "run", "demo"], proj)
    _wait_for_units(proj / ".armstone", 2)
    os.kill(proc.pid, signal.SIGKILL)
    proc.wait(timeout=30)
    unit = next(p for p in (proj / ".armstone" / "units").glob("*/u0"))
    (unit / "x.npz").write_bytes(b"garbage")
    resumed = cli(["pipeline", "run", "demo"], proj)
    assert resumed.returncode == 0
    assert "checkpoint 'u0' is damaged" in resumed.stdout
    ref = make_project(tmp_path / "ref", SLOW)
    assert cli(["pipeline", "run", "demo"], ref).returncode == 0
    assert _artifact_bytes(proj / ".armstone") == _artifact_bytes(ref / ".armstone")


def test_two_concurrent_runs_share_one_store(tmp_path: Path) -> None:
    proj = make_project(tmp_path, SLOW)
    a = popen(["pipeline", "run", "demo"], proj)
    time.sleep(0.3)
    b = popen(["pipeline", "run", "demo"], proj)
    out_a, err_a = a.communicate(timeout=120)
    out_b, err_b = b.communicate(timeout=120)
    assert a.returncode == 0, err_a
    assert b.returncode == 0, err_b
    both = out_a + out_b
    assert "waiting for it" in both and "made meanwhile by another run" in both
    store = proj / ".armstone"
    assert len(list((store / "artifacts").iterdir())) == 2
    assert not list((store / "tmp").iterdir())
    for d in (store / "artifacts").iterdir():
        json.loads((d / "manifest.json").read_text())
    assert cli(["pipeline", "status", "demo"], proj).returncode == 0
