"""A run's own copy of its report: the same page, headed by what made this run.

The report artifact is the same for the same results, so it cannot say when or how a run was
made. ``pipeline run`` writes a copy of ``report.html`` (and ``timings.html``) into the run folder
with a header: the date, the command line, the overrides, armstone's version and git commit. A
``<base>`` element points the page's figures at the artifact, so nothing is copied twice and the
page still opens offline.
"""

from __future__ import annotations

import re
from collections.abc import Sequence
from pathlib import Path


def _escape(text: str) -> str:
    """``html.escape(text)`` (quotes too), without importing :mod:`html`, whose entity table and
    regex cost every warm no-op 8 M instructions (valgrind cachegrind)."""
    return (text.replace("&", "&amp;").replace("<", "&lt;").replace(">", "&gt;")
            .replace('"', "&quot;").replace("'", "&#x27;"))


def with_run_header(page: str, fields: Sequence[tuple[str, str]], artifact_dir: Path) -> str:
    """``page`` with a ``<base>`` on ``artifact_dir`` and a header table of ``fields`` under its title."""
    base = f'<base href="{_escape(artifact_dir.resolve().as_uri())}/">'
    rows = "".join(f"<tr><th>{_escape(k)}</th><td><code>{_escape(v)}</code></td></tr>" for k, v in fields)
    header = f'<table class="run-header">{rows}</table>'
    page = page.replace("<head>", "<head>" + base, 1)
    return re.sub(r"(</h1>)", lambda m: m.group(1) + header, page, count=1)


def git_commit(folder: Path) -> str:
    """The git commit ``folder`` is checked out at (with ``+changes`` when the tree is dirty), or a sentence."""
    import subprocess

    try:  # one git process: the commit is status's "# branch.oid" header, each change a line of its own
        status = subprocess.run(["git", "-C", str(folder), "status", "--porcelain=v2", "--branch",
                                 "--untracked-files=no"], capture_output=True, text=True, timeout=10)
    except (OSError, subprocess.SubprocessError):
        return "git not available"
    lines = status.stdout.splitlines()
    head = next((ln.split()[2] for ln in lines if ln.startswith("# branch.oid ")), "(initial)")
    if status.returncode != 0 or head == "(initial)":  # no commit yet counts as no checkout, as before
        return "not a git checkout"
    return head + (" +changes" if any(not ln.startswith("#") for ln in lines) else "")
