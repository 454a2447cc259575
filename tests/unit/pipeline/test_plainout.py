"""The reporter writes a line to a file or a pipe itself only when rich would write exactly that
line; every line comes out as rich's console writes it."""

from __future__ import annotations

import io
import json
import subprocess
import sys

import numpy as np
from rich.console import Console

from armstone.pipeline.plainout import plain_line, plain_stream
from armstone.pipeline.progress import Reporter

#: Characters rich may treat apart (colons of emoji codes, tabs, control characters, white space
#: at a line's end, a newline), beside plain ones.
_ALPHABET = list("ab :-_()/.\t\r\n\x07\x1b ") + ["smile", "x", "é", "\u00a0", "  cached  "]


def _rich(text: str, style: str | None = None) -> str:
    out = io.StringIO()
    Console(file=out, highlight=False, soft_wrap=True).print(text, style=style, markup=False)
    return out.getvalue()


def _lines(n: int) -> list[str]:
    rng = np.random.default_rng(0)
    return ["".join(rng.choice(_ALPHABET, size=rng.integers(0, 12))) for _ in range(n)]


def test_a_line_written_plainly_is_what_rich_writes():
    lines = _lines(3000) + ["  cached  task (slice) 6527217d17b4", "done: metrics in /tmp/r/metrics.json"]
    plain = [t for t in lines if plain_line(t)]
    assert len(plain) > 300 and len(plain) < len(lines)  # both kinds are drawn
    assert [_rich(t) for t in plain] == [t + "\n" for t in plain]


def test_the_reporter_writes_every_line_as_rich_does():
    lines = _lines(400) + [":smile: a:b:c", "tab\there", "trailing "]
    out = io.StringIO()
    reporter = Reporter(stream=out)
    for t in lines:
        reporter.line(t)
        reporter.warn(t)
    assert out.getvalue() == "".join(_rich(t) + _rich(f"warning: {t}", style="yellow") for t in lines)
    assert reporter.plain


def test_a_terminal_or_a_forced_colour_goes_to_rich(monkeypatch):
    class Tty(io.StringIO):
        def isatty(self) -> bool:
            return True

    assert not plain_stream(Tty())
    assert plain_stream(io.StringIO())
    monkeypatch.setenv("FORCE_COLOR", "1")
    assert not plain_stream(io.StringIO())


def test_plain_lines_to_a_pipe_import_no_rich():
    code = ("import sys, json\nfrom armstone.pipeline.progress import Reporter\nr = Reporter()\n"
            "r.info('  cached  task (slice) 6527217d17b4')\nr.warn('a warning')\nassert r.plain\n"
            "print(json.dumps(sorted(m for m in sys.modules if m.startswith('rich'))))\n")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    first, second, modules = out.splitlines()
    assert (first, second) == ("  cached  task (slice) 6527217d17b4", "warning: a warning")
    assert json.loads(modules) == []
