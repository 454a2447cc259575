"""Store problems are one clear message and exit 2, never a traceback: a read-only store (which
still serves everything that only reads), a store path that is a file, a full disk. Staging a
failed write leaves is removed, and gc leaves a running stage's files alone."""

from __future__ import annotations

import contextlib
import ctypes
import os
import resource
import signal
import subprocess
import sys
import time
from collections.abc import Callable, Iterator
from pathlib import Path

import pytest
from helpers import cli, env, make_project, popen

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

_PR_CAPBSET_DROP = 24
_CAP_DAC_OVERRIDE, _CAP_DAC_READ_SEARCH, _CAP_FOWNER = 1, 2, 3


def _run(args: list[str], cwd: Path, preexec: Callable[[], None] | None = None,
         extra_env: dict[str, str] | None = None) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, "-m", "armstone", *args], cwd=cwd, env={**env(), **(extra_env or {})},
                          text=True, capture_output=True, timeout=120, preexec_fn=preexec)


def _no_permission_override() -> None:
    """In the child: even root may not write where the mode bits say no (drop the DAC capabilities)."""
    if os.geteuid() == 0:
        libc = ctypes.CDLL(None, use_errno=True)
        for cap in (_CAP_DAC_OVERRIDE, _CAP_DAC_READ_SEARCH, _CAP_FOWNER):
            if libc.prctl(_PR_CAPBSET_DROP, cap, 0, 0, 0) != 0:
                os._exit(99)


@contextlib.contextmanager
def _read_only(store: Path) -> Iterator[None]:
    """Make every folder and file of ``store`` read-only for the duration (the kernel enforces it)."""
    paths = [store, *store.rglob("*")]
    for p in sorted(paths, reverse=True):
        p.chmod(0o555 if p.is_dir() else 0o444)
    try:
        yield
    finally:
        for p in paths:
            p.chmod(0o755 if p.is_dir() else 0o644)


def _assert_clean_error(r: subprocess.CompletedProcess[str], *says: str) -> None:
    assert r.returncode == 2, (r.returncode, r.stdout, r.stderr)
    assert "Traceback" not in r.stdout + r.stderr, r.stderr
    errors = [ln for ln in r.stderr.splitlines() if ln.startswith("error:")]
    assert len(errors) == 1, r.stderr
    for s in says:
        assert s in errors[0], errors[0]


def test_a_read_only_store_serves_every_read_and_refuses_writes_clearly(tmp_path: Path) -> None:
    proj = make_project(tmp_path / "p")
    assert cli(["pipeline", "run", "demo"], proj).returncode == 0
    store = proj / ".armstone"
    probe = _run(["--version"], proj, _no_permission_override)
    if probe.returncode == 99:
        pytest.skip("running as root without CAP_SETPCAP: cannot make a store read-only for this process")
    with _read_only(store):
        warm = _run(["pipeline", "run", "demo"], proj, _no_permission_override)
        assert warm.returncode == 0, warm.stderr
        assert warm.stdout.count("cached  ") == 2
        assert warm.stdout.count("warning: the artifact store") == 1 and "so it is used read-only" in warm.stdout
        for args in (["pipeline", "status", "demo"], ["artifacts", "ls"], ["artifacts", "verify", "--all"],
                     ["report", "demo"]):
            r = _run(args, proj, _no_permission_override)
            assert "Traceback" not in r.stderr, (args, r.stderr)
            assert r.stderr.count("warning: the artifact store") <= 1, (args, r.stderr)
            if args[0] != "report":  # the demo has no report stage; it must say so, not crash
                assert r.returncode == 0, (args, r.stdout, r.stderr)
        key = next(d.name for d in (store / "artifacts").iterdir())
        assert _run(["artifacts", "show", key[:12]], proj, _no_permission_override).returncode == 0
        _assert_clean_error(_run(["pipeline", "run", "demo", "--set", "total.scale=3"], proj, _no_permission_override),
                            "stage 'total' has to run", "is read-only")
        _assert_clean_error(_run(["artifacts", "gc"], proj, _no_permission_override), "read-only")
    assert cli(["pipeline", "status", "demo"], proj).returncode == 0


@pytest.mark.parametrize("args", [["pipeline", "run", "demo"], ["pipeline", "status", "demo"], ["artifacts", "ls"],
                                  ["artifacts", "verify", "--all"], ["artifacts", "gc"]])
def test_a_store_path_that_is_a_file_is_one_message(tmp_path: Path, args: list[str]) -> None:
    proj = make_project(tmp_path)
    (proj / "not-a-dir").write_text("x")
    r = _run(args, proj, extra_env={"ARMSTONE_STORE": str(proj / "not-a-dir")})
    _assert_clean_error(r, "is not a directory")
    r = _run(args, proj, extra_env={"ARMSTONE_STORE": str(proj / "not-a-dir" / "below")})
    _assert_clean_error(r, "not a directory")


def _file_size_limit(n: int) -> Callable[[], None]:
    def limit() -> None:
        resource.setrlimit(resource.RLIMIT_FSIZE, (n, n))

    return limit


def test_a_full_disk_is_one_message_leaves_no_staging_and_keeps_finished_units(tmp_path: Path) -> None:
    """The kernel refuses the write of unit u1 (a file size limit: EFBIG, as ENOSPC would)."""
    pipe = "stages:\n  source:\n    uses: demo_source\n    config: {units: 3, n: 3, blob_bytes: 4000000}\n"
    proj = make_project(tmp_path, pipe)
    r = _run(["pipeline", "run", "demo"], proj, _file_size_limit(1_000_000))
    _assert_clean_error(r, "no space left while stage 'source' wrote its files", "File too large")
    store = proj / ".armstone"
    assert not list((store / "tmp").iterdir()), "a staging folder was left behind"
    (units,) = (store / "units").iterdir()
    assert sorted(p.name for p in units.iterdir()) == ["u0"], "a half-written unit was left, or u0 was lost"
    again = cli(["pipeline", "run", "demo"], proj)
    assert again.returncode == 0, again.stderr
    assert "resuming source: 1 unit(s) already done (u0)" in again.stdout


def _wait_for_units(store: Path, n: int, timeout: float = 60) -> None:
    t0 = time.monotonic()
    while time.monotonic() - t0 < timeout:
        if len([p for p in (store / "units").glob("*/*") if (p / "unit.json").is_file()]) >= n:
            return
        time.sleep(0.05)
    raise AssertionError(f"{n} units never appeared")


def test_staging_a_killed_run_left_is_removed_by_the_next_run(tmp_path: Path) -> None:
    proj = make_project(tmp_path, SLOW)
    store = proj / ".armstone"
    proc = popen(["pipeline", "run", "demo"], proj)
    _wait_for_units(store, 2)
    time.sleep(0.2)  # inside unit u2's sleep: its file is written, not committed
    os.kill(proc.pid, signal.SIGKILL)
    proc.wait(timeout=30)
    left = list((store / "tmp").iterdir()) + list(store.glob("units/*/.*.tmp-*"))
    assert len(left) >= 2, left
    again = cli(["pipeline", "run", "demo"], proj)
    assert again.returncode == 0, again.stderr
    assert "removed 2 staging folder(s) a failed write left" in again.stdout
    assert not list((store / "tmp").iterdir()) and not list(store.glob("units/*/.*"))


def test_gc_during_a_stage_leaves_its_checkpoints_and_staging_alone(tmp_path: Path) -> None:
    proj = make_project(tmp_path, SLOW)
    store = proj / ".armstone"
    proc = popen(["pipeline", "run", "demo"], proj)
    try:
        _wait_for_units(store, 2)
        (units,) = (store / "units").iterdir()
        gc = cli(["artifacts", "gc"], proj)
        assert gc.returncode == 0, gc.stderr
        assert f"kept units/{units.name} (in use: pid {proc.pid} holds its lock)" in gc.stdout
        assert f"kept tmp/{units.name}.{proc.pid}." in gc.stdout
        assert "removed" not in gc.stdout
        assert (units / "u0" / "unit.json").is_file()
        out, err = proc.communicate(timeout=120)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == 0, err
    assert "resuming" not in out and "damaged" not in out
    after = cli(["artifacts", "gc"], proj)
    assert after.returncode == 0 and "0 item(s)" in after.stdout
