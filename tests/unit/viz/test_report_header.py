"""A run's own report copy: the header says when and how the run was made; figures point at the artifact."""

from __future__ import annotations

from pathlib import Path

from armstone.viz.report_header import git_commit, with_run_header


def test_header_and_base(tmp_path):
    art = tmp_path / "store" / "artifacts" / "abc"
    art.mkdir(parents=True)
    page = '<!DOCTYPE html><html><head><meta charset="utf-8"></head><body><h1>t</h1><img src="fig/a.png"></body></html>'
    out = with_run_header(page, [("command", "armstone pipeline run smoke --set 'a.b=<1>'"), ("overrides", "a.b=<1>")], art)
    assert f'<base href="{art.resolve().as_uri()}/">' in out
    head, body = out.split("</h1>", 1)
    assert body.startswith('<table class="run-header">') and "&lt;1&gt;" in body and "<1>" not in body
    assert '<img src="fig/a.png">' in out  # resolved against the base: the artifact's figure


def test_git_commit_of_this_checkout_and_of_a_plain_folder(tmp_path):
    root = Path(__file__).resolve().parents[3]
    sha = git_commit(root)
    assert len(sha.split()[0]) == 40 or sha == "git not available"
    assert git_commit(tmp_path) in ("not a git checkout", "git not available")


def test_the_header_escapes_as_html_escape_does():
    import html

    import numpy as np

    from armstone.viz.report_header import _escape

    rng = np.random.default_rng(0)
    alphabet = list("&<>\"'a ;#x27") + ["&amp;", "é", "\n"]
    texts = ["".join(rng.choice(alphabet, size=rng.integers(0, 10))) for _ in range(2000)]
    assert [_escape(t) for t in texts] == [html.escape(t) for t in texts]


def test_git_commit_says_which_commit_and_whether_tracked_files_changed(tmp_path):
    import shutil
    import subprocess

    if shutil.which("git") is None:
        return
    git = ["git", "-C", str(tmp_path), "-c", "user.email=t@example.org", "-c", "user.name=t"]
    subprocess.run([*git, "init", "-q"], check=True)
    assert git_commit(tmp_path) == "not a git checkout"  # no commit yet
    (tmp_path / "a.txt").write_text("1")
    subprocess.run([*git, "add", "a.txt"], check=True)
    subprocess.run([*git, "commit", "-q", "-m", "one"], check=True)
    sha = subprocess.run([*git, "rev-parse", "HEAD"], check=True, capture_output=True, text=True).stdout.strip()
    (tmp_path / "new.txt").write_text("untracked files do not count")
    assert git_commit(tmp_path) == sha
    (tmp_path / "a.txt").write_text("2")
    assert git_commit(tmp_path) == sha + " +changes"
