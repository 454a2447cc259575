"""The command line resolves a pipeline with the cycle collector paused, then, in the command's own
process, moves what it made out of the collector's sight (``armstone.cli._collector_paused``): the
collector must be on again before any stage runs, off again only if it was off, and a caller that
runs the CLI in its own process (``main(argv)``) keeps everything in the collector's sight."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1].parent


def _after_load(prelude: str, command_process: bool = True) -> list[str]:
    code = (
        "import gc\n"
        f"{prelude}\n"
        "from armstone import cli\n"
        f"cli._FREEZE_AFTER_LOAD = {command_process}\n"
        "p = cli._load('smoke', [])\n"
        "print(len(p.stages), gc.isenabled(), gc.get_freeze_count() > 0)\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True, cwd=ROOT).stdout
    return out.split()


def test_the_collector_is_on_again_after_loading_and_the_configs_are_frozen():
    assert _after_load("") == ["9", "True", "True"]


def test_a_collector_turned_off_stays_off():
    assert _after_load("gc.disable()") == ["9", "False", "True"]


def test_a_caller_running_the_cli_in_its_own_process_keeps_its_collector():
    assert _after_load("", command_process=False) == ["9", "True", "False"]


def test_only_the_command_lines_own_entry_freezes():
    code = ("import sys\nfrom armstone import cli\ncli.main(['stages'])\nprint('FREEZE', cli._FREEZE_AFTER_LOAD)\n"
            "sys.argv = ['armstone', 'stages']\ntry:\n    cli.main()\nexcept SystemExit:\n    pass\n"
            "print('FREEZE', cli._FREEZE_AFTER_LOAD)\n")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True, cwd=ROOT).stdout
    assert [ln.split()[1] for ln in out.splitlines() if ln.startswith("FREEZE ")] == ["False", "True"]


def _command_line(*args: str) -> list[str]:
    """``armstone ARGS`` run as the command line's own process (``main()``): is the collector on
    at its end, and was anything frozen?"""
    code = ("import gc, sys\nfrom armstone import cli\n"
            f"sys.argv = ['armstone', *{list(args)!r}]\ntry:\n    cli.main()\nexcept SystemExit:\n    pass\n"
            "print('GC', gc.isenabled(), gc.get_freeze_count() > 0)\n")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True, cwd=ROOT).stdout
    return next(ln for ln in out.splitlines() if ln.startswith("GC ")).split()[1:]


def test_a_pipeline_command_line_pauses_the_collector_until_loaded_then_resumes_it():
    assert _command_line("pipeline", "show", "smoke") == ["True", "True"]
    assert _command_line("pipeline", "dag", "smoke") == ["True", "True"]


def test_a_pipeline_command_line_that_never_loads_resumes_the_collector():
    assert _command_line("pipeline", "run", "--help") == ["True", "False"]
    assert _command_line("pipeline", "run", "smoke", "--no-such-option") == ["True", "False"]
    assert _command_line("pipeline", "show", "no-such-pipeline") == ["True", "True"]
