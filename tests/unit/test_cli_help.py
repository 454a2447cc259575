"""Every command, argument and option of the CLI says what it is for in --help."""

from __future__ import annotations


def _walk(cmd, path):
    subs = getattr(cmd, "commands", None)
    if subs:
        for name, sub in subs.items():
            yield from _walk(sub, [*path, name])
    else:
        yield path, cmd


def test_every_command_and_option_has_help():
    import typer

    from armstone.cli import app

    missing = []
    for path, cmd in _walk(typer.main.get_command(app), ["armstone"]):
        if not (cmd.help or "").strip():
            missing.append(" ".join(path))
        missing += [f"{' '.join(path)} {p.name}" for p in cmd.params if not (getattr(p, "help", None) or "").strip()]
    assert missing == []


def test_help_names_the_sweep_shorthand():
    import typer
    from typer.testing import CliRunner

    from armstone.cli import app

    out = CliRunner().invoke(app, ["sweep", "--help"]).output
    assert "armstone sweep PIPELINE --axis" in " ".join(out.split())


def test_stages_prints_plain_text():
    from armstone.cli_views import plain

    assert plain("Stage ``export``: the bag, see :class:`armstone.sim.SimTrace` and ``layer<L>/x``") == \
        "the bag, see SimTrace and layer<L>/x"
    assert plain("the `kind:` key") == "the kind: key"


def test_stages_command_has_no_markup(capsys):
    from armstone.cli import main

    assert main(["stages"]) == 0
    out = capsys.readouterr().out
    assert "``" not in out and ":class:" not in out and "Stage ``" not in out and "simulate (version" in out
