"""Run folders: ``runs/<pipeline>/<timestamp>/`` with the resolved pipeline, log and metrics."""

from __future__ import annotations

import json
import os
from dataclasses import dataclass
from datetime import datetime, timezone
from pathlib import Path
from typing import Any

from armstone.errors import InputError
from armstone.pipeline.errors import StoreError
from armstone.pipeline.fsutil import describe_os_error, write_json_atomic


def default_runs_dir(cwd: Path | None = None) -> Path:
    """``$ARMSTONE_RUNS`` or ``runs/`` under the working directory."""
    env = os.environ.get("ARMSTONE_RUNS")
    return Path(env) if env else (cwd or Path.cwd()) / "runs"


@dataclass
class RunFolder:
    """One run's record on disk."""

    dir: Path

    @classmethod
    def create(cls, runs_dir: Path | None, pipeline: Any, keys: dict[str, str]) -> RunFolder:
        from armstone.pipeline.spec import dump_resolved

        base = Path(runs_dir) if runs_dir else default_runs_dir()
        stamp = datetime.now(timezone.utc).strftime("%Y%m%d-%H%M%S-%f")
        d = base / pipeline.name / stamp
        try:
            d.mkdir(parents=True, exist_ok=False)
            (d / "pipeline.yaml").write_text(dump_resolved(pipeline, keys))
            write_json_atomic(d / "status.json", {"pipeline": pipeline.name, "state": "running", "keys": keys})
        except OSError as exc:
            raise StoreError(describe_os_error(exc, f"making the run folder {d} (--runs-dir or ARMSTONE_RUNS moves it)")) from exc
        return cls(d)

    def finish(self, metrics: dict[str, dict[str, float]], decisions: list[dict[str, str]], failed: str | None) -> None:
        try:
            write_json_atomic(self.dir / "metrics.json", metrics)
            status = json.loads((self.dir / "status.json").read_text())
            status.update({"state": "failed" if failed else "done", "failed_stage": failed, "decisions": decisions})
            write_json_atomic(self.dir / "status.json", status)
        except OSError as exc:
            raise StoreError(describe_os_error(exc, f"writing the run record {self.dir}")) from exc

    def metrics(self) -> dict[str, dict[str, float]]:
        return json.loads((self.dir / "metrics.json").read_text())

    def status(self) -> dict[str, Any]:
        return json.loads((self.dir / "status.json").read_text())


def find_run(ref: str, runs_dir: Path | None = None) -> RunFolder:
    """A run by folder path, by pipeline name (its latest run), or ``latest`` (the newest of all)."""
    base = Path(runs_dir) if runs_dir else default_runs_dir()
    p = Path(ref)
    if (p / "status.json").is_file():
        return RunFolder(p)
    candidates: list[Path] = []
    if ref == "latest":
        candidates = [d for d in base.glob("*/*") if (d / "status.json").is_file()]
        candidates.sort(key=lambda d: d.name)
    elif (base / ref).is_dir():
        candidates = sorted(d for d in (base / ref).iterdir() if (d / "status.json").is_file())
    if not candidates:
        raise InputError(f"no run {ref!r}: give a run folder, a pipeline name with runs under {base}, or 'latest'",
                         file=ref)
    return RunFolder(candidates[-1])
