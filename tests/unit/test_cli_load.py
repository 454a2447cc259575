"""The command line resolves a pipeline with the cycle collector paused, then moves what it made
out of the collector's sight (``armstone.cli._collector_paused``): the collector must be on again
before any stage runs, and off again only if it was off."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1].parent


def _after_load(prelude: str) -> list[str]:
    code = (
        "import gc\n"
        f"{prelude}\n"
        "from armstone import cli\n"
        "p = cli._load('smoke', [])\n"
        "print(len(p.stages), gc.isenabled(), gc.get_freeze_count() > 0)\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True, cwd=ROOT).stdout
    return out.split()


def test_the_collector_is_on_again_after_loading_and_the_configs_are_frozen():
    assert _after_load("") == ["9", "True", "True"]


def test_a_collector_turned_off_stays_off():
    assert _after_load("gc.disable()") == ["9", "False", "True"]
