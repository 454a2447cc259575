"""Running the ``armstone`` command with another git revision's package, for paired benchmarks
(``bench_layer_cpu.py``, ``bench_irm_stage.py``): the revision's ``armstone`` folder is extracted
with ``git archive`` and put first on the path, ahead of the editable install's finder; the
pipeline and config files stay this checkout's."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def extract_revision(rev: str, into: Path) -> Path:
    """``rev``'s ``armstone`` package under ``into`` (created); returns ``into``."""
    into.mkdir(parents=True, exist_ok=True)
    archive = subprocess.run(["git", "archive", rev, "armstone"], cwd=ROOT, capture_output=True, check=True)
    subprocess.run(["tar", "-x", "-C", str(into)], input=archive.stdout, check=True)
    return into


def armstone_command(argv: list[str], code: Path | None) -> list[str]:
    """The command line running ``armstone ARGV[1:]`` with this checkout's package (``code`` None) or
    with the package extracted at ``code``."""
    if code is None:
        return [sys.executable, "-m", "armstone", *argv[1:]]
    boot = (f"import runpy, sys; sys.meta_path[:] = [f for f in sys.meta_path if not "
            f"getattr(f, '__module__', '').startswith('__editable__')]; sys.path.insert(0, {str(code)!r}); "
            f"sys.argv = {argv!r}; runpy.run_module('armstone', run_name='__main__', alter_sys=True)")
    return [sys.executable, "-c", boot]
