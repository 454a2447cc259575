"""In the command's own process, pydantic looks for no plugins while a pipeline loads
(``armstone.cli._pydantic_plugins_off``); the variable that says so is gone again afterwards, a
value the user set is kept, and a caller running the CLI in its own process is left alone."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1].parent


def _after_load(command_process: bool = True, user_value: str | None = None) -> list[str]:
    code = (
        "import os\n"
        "from armstone import cli\n"
        f"cli._FREEZE_AFTER_LOAD = {command_process}\n"
        "p = cli._load('smoke', [])\n"
        "from pydantic.plugin import _loader\n"
        "print(len(p.stages), _loader._plugins is None, os.environ.get('PYDANTIC_DISABLE_PLUGINS', '-'))\n"
    )
    env = {k: v for k, v in os.environ.items() if k != "PYDANTIC_DISABLE_PLUGINS"}
    if user_value is not None:
        env["PYDANTIC_DISABLE_PLUGINS"] = user_value
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True, cwd=ROOT,
                         env=env).stdout
    return out.split()


def test_the_command_process_loads_without_looking_for_plugins_and_restores_the_variable():
    assert _after_load() == ["9", "True", "-"]


def test_a_caller_running_the_cli_in_its_own_process_gets_its_plugins_looked_up():
    assert _after_load(command_process=False) == ["9", "False", "-"]


def test_a_variable_the_user_set_is_kept():
    # "logfire" names one plugin to leave out: pydantic looks the others up, as the user asked
    assert _after_load(user_value="logfire") == ["9", "False", "logfire"]
