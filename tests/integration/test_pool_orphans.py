"""Pool workers die with the CLI: SIGKILL it while its workers are busy and none survives 5 s.

Once with the engine's demo stage (ctx.map of slow items) and once in the real IRM stage, whose
map is built over the same pool as TCPP's layer planning.
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
from helpers import make_project, popen

ROOT = Path(__file__).resolve().parents[2]


def _children() -> dict[int, int]:
    """pid -> parent pid of every process."""
    out = {}
    for d in Path("/proc").iterdir():
        if d.name.isdigit():
            try:
                out[int(d.name)] = int((d / "stat").read_text().rsplit(") ", 1)[1].split()[1])
            except (OSError, IndexError, ValueError):
                pass
    return out


def _descendants(pid: int) -> set[int]:
    parents = _children()
    found, frontier = set(), {pid}
    while frontier:
        frontier = {c for c, p in parents.items() if p in frontier} - found
        found |= frontier
    return found


def _alive(pid: int) -> bool:
    try:
        state = Path(f"/proc/{pid}/stat").read_text().rsplit(") ", 1)[1][:1]
    except OSError:
        return False
    return state != "Z"


def _busy_workers(pid: int, n: int, timeout: float) -> set[int]:
    """Wait until ``pid`` has ``n`` pool workers (spawned interpreters) running; return all descendants."""
    t0 = time.monotonic()
    while time.monotonic() - t0 < timeout:
        kids = _descendants(pid)
        workers = [k for k in kids if b"multiprocessing.spawn" in _cmdline(k) or b"spawn_main" in _cmdline(k)]
        if len(workers) >= n:
            time.sleep(1.0)  # let them pick up work
            return _descendants(pid)
        time.sleep(0.1)
    raise AssertionError(f"no {n} pool workers under {pid} after {timeout} s")


def _cmdline(pid: int) -> bytes:
    try:
        return Path(f"/proc/{pid}/cmdline").read_bytes()
    except OSError:
        return b""


def _kill_and_check(proc: subprocess.Popen, kids: set[int]) -> None:
    assert kids, "the CLI had no child processes"
    os.kill(proc.pid, signal.SIGKILL)
    proc.wait(timeout=30)
    time.sleep(5.0)
    survivors = {k for k in kids if _alive(k)}
    for k in survivors:  # do not leave them to the next test
        os.kill(k, signal.SIGKILL)
    assert not survivors, f"{len(survivors)} of {len(kids)} children survived the CLI by 5 s: {survivors}"


def test_demo_pool_workers_die_with_a_killed_cli(tmp_path: Path) -> None:
    pipe = "stages:\n  source:\n    uses: demo_source\n    config: {units: 1, map_delay_s: 120}\n"
    proj = make_project(tmp_path, pipe)
    proc = popen(["pipeline", "run", "demo", "--workers", "2"], proj)
    try:
        kids = _busy_workers(proc.pid, 2, timeout=60)
    except BaseException:
        proc.kill()
        raise
    _kill_and_check(proc, kids)


@pytest.mark.slow
def test_irm_pool_workers_die_with_a_killed_cli(tmp_path: Path) -> None:
    env = {k: v for k, v in os.environ.items() if not k.startswith("ARMSTONE_")}
    proc = subprocess.Popen([sys.executable, "-m", "armstone", "pipeline", "run", str(ROOT / "pipelines" / "smoke.yaml"),
                             "--until", "irm", "--workers", "2"], cwd=tmp_path, env=env,
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        kids = _busy_workers(proc.pid, 2, timeout=240)
    except BaseException:
        proc.kill()
        raise
    _kill_and_check(proc, kids)


def test_sweep_pool_workers_die_with_a_killed_cli(tmp_path: Path) -> None:
    pipe = "stages:\n  source:\n    uses: demo_source\n    config: {units: 1, map_delay_s: 120}\n"
    proj = make_project(tmp_path, pipe)
    proc = popen(["sweep", "demo", "--axis", "source.n=3,4", "--workers", "2"], proj)
    try:
        kids = _busy_workers(proc.pid, 2, timeout=60)
    except BaseException:
        proc.kill()
        raise
    _kill_and_check(proc, kids)
