"""``armstone pipeline ...`` is parsed by a root holding only the pipeline group
(``armstone.cli._app_for``: typer builds every command it holds before parsing); its help, usage
lines and errors are the full app's."""

from __future__ import annotations

import pytest

from armstone import cli


def _outputs(capsys: pytest.CaptureFixture[str], argv: list[str]) -> tuple[int, str, str]:
    code = cli.main(argv)
    out = capsys.readouterr()
    return code, out.out, out.err


@pytest.mark.parametrize("argv", [
    ["pipeline"], ["pipeline", "--help"], ["pipeline", "run", "--help"], ["pipeline", "show", "--help"],
    ["pipeline", "run"], ["pipeline", "runn", "smoke"], ["pipeline", "run", "smoke", "--no-such"],
    ["pipeline", "run", "smoke", "--workers", "x"], ["pipeline", "--version"],
])
def test_a_pipeline_command_line_reads_as_with_the_full_app(argv, capsys, monkeypatch):
    slim = _outputs(capsys, argv)
    monkeypatch.setattr(cli, "_app_for", lambda args: cli.app)
    assert _outputs(capsys, argv) == slim


def test_only_pipeline_command_lines_get_the_slim_root():
    slim = cli._app_for(["pipeline", "run", "smoke"])
    assert slim is not cli.app and [g.name for g in slim.registered_groups] == ["pipeline"]
    assert cli._app_for(["stages"]) is cli.app and cli._app_for([]) is cli.app
