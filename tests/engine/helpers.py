"""Shared helpers of the engine tests: a throwaway project and ways to call the CLI."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path


HERE = Path(__file__).parent

DEMO_PIPELINE = """\
name: demo
stages:
  source:
    uses: demo_source
    config:
      - configs/source.yaml
      - {units: 3}
  total:
    uses: demo_sum
    inputs: {source: source}
    config: {scale: 2.0}
"""


def make_project(root: Path, pipeline: str = DEMO_PIPELINE, name: str = "demo",
                 files: dict[str, str] | None = None) -> Path:
    """A project folder with pipelines/<name>.yaml and config files; returns the folder."""
    (root / "pipelines").mkdir(parents=True, exist_ok=True)
    (root / "pipelines" / f"{name}.yaml").write_text(pipeline)
    for rel, text in {"configs/source.yaml": "n: 4\noffset_m: 3 cm\n", **(files or {})}.items():
        (root / rel).parent.mkdir(parents=True, exist_ok=True)
        (root / rel).write_text(text)
    return root


def env(extra: dict[str, str | None] | None = None) -> dict[str, str]:
    """The CLI's environment: the demo stages registered, plus ``extra`` (None removes a variable)."""
    e = dict(os.environ)
    e["ARMSTONE_PLUGINS"] = "demo_stages"
    e["PYTHONPATH"] = os.pathsep.join([str(HERE), e.get("PYTHONPATH", "")]).rstrip(os.pathsep)
    e.pop("ARMSTONE_STORE", None)
    e.pop("ARMSTONE_RUNS", None)
    for k, v in (extra or {}).items():
        if v is None:
            e.pop(k, None)
        else:
            e[k] = v
    return e


def cli(args: list[str], cwd: Path, timeout: float = 120,
        extra_env: dict[str, str | None] | None = None) -> subprocess.CompletedProcess[str]:
    """Run ``armstone ARGS`` in a subprocess (a fresh interpreter, as a user would)."""
    return subprocess.run([sys.executable, "-m", "armstone", *args], cwd=cwd, env=env(extra_env), text=True,
                          capture_output=True, timeout=timeout)


def popen(args: list[str], cwd: Path) -> subprocess.Popen[str]:
    return subprocess.Popen([sys.executable, "-m", "armstone", *args], cwd=cwd, env=env(), text=True,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE)
