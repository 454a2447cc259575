"""Shared test set-up: the engine's demo stages are importable and registered for subprocesses."""

from __future__ import annotations

import os
import shutil
import sys
import tempfile
from pathlib import Path

import pytest

ENGINE_DEMO = Path(__file__).parent / "engine"
sys.path.insert(0, str(ENGINE_DEMO))
os.environ.setdefault("MPLBACKEND", "Agg")


@pytest.fixture
def inproc(monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]):
    """Call the CLI in this process: ``code, out, err = inproc(["pipeline", "run", "demo"], cwd)``."""
    from armstone.cli import main

    monkeypatch.setenv("ARMSTONE_PLUGINS", "demo_stages")
    monkeypatch.delenv("ARMSTONE_STORE", raising=False)
    monkeypatch.delenv("ARMSTONE_RUNS", raising=False)

    def call(args: list[str], cwd: Path) -> tuple[int, str, str]:
        monkeypatch.chdir(cwd)
        capsys.readouterr()
        code = main(list(args))
        out, err = capsys.readouterr()
        return code, out, err

    return call


@pytest.fixture
def ray_env(tmp_path: Path):
    """Variables that keep a test's Ray away from the user's: its own HOME (a local Ray writes
    ~/.ray/auth_token there), Ray temp dir and matplotlib cache, and none of the user's RAY_* settings
    (None removes a variable, for ``helpers.cli(..., extra_env=...)``)."""
    ray_tmp = Path(tempfile.mkdtemp(prefix="ar"))  # short: Ray's socket paths live under it
    for name in ("home", "mpl"):
        (tmp_path / "ray-user" / name).mkdir(parents=True)
    env: dict[str, str | None] = {k: None for k in os.environ if k.startswith("RAY_")}
    env.update(HOME=str(tmp_path / "ray-user" / "home"), MPLCONFIGDIR=str(tmp_path / "ray-user" / "mpl"),
               RAY_TMPDIR=str(ray_tmp))
    yield env
    shutil.rmtree(ray_tmp, ignore_errors=True)
