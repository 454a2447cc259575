"""How the CLI prints things: rich tables and plain text. No logic beyond presentation."""

from __future__ import annotations

import sys
from pathlib import Path
from typing import Any

from rich.console import Console
from rich.table import Table


def _console() -> Console:
    """A console on the current stdout: a terminal's width, or no width limit when stdout is a file
    or a pipe (rich would otherwise cut tables at 80 columns there)."""
    tty = sys.stdout.isatty()
    return Console(highlight=False, soft_wrap=True, width=None if tty else 100_000, no_color=not tty)

_STATUS_STYLE = {"cached": "green", "stale": "yellow", "missing": "red", "damaged": "bold red"}
_VERDICT_STYLE = {"ok": "green", "better": "cyan", "regressed": "bold red", "missing": "bold red"}


def _fmt(v: Any) -> str:
    if v is None:
        return "-"
    if isinstance(v, float):
        return f"{v:.6g}"
    return str(v)


def status_table(pipeline: str, decisions: list[Any]) -> None:
    t = Table(title=f"pipeline {pipeline}", title_justify="left")
    for col in ("stage", "uses", "status", "key", "why"):
        t.add_column(col)
    for d in decisions:
        t.add_row(d.stage, d.kind, f"[{_STATUS_STYLE[d.status]}]{d.status}[/]", d.key[:12],
                  "" if d.status == "cached" else d.reason)
    _console().print(t)


def dag_text(p: Any, dot: bool) -> str:
    if dot:
        lines = [f'digraph "{p.name}" {{', "  rankdir=LR;"]
        for st in p.stages.values():
            lines.append(f'  "{st.name}" [label="{st.name}\\n({st.kind})", shape=box];')
            for slot, ref in st.inputs.items():
                for r in ref if isinstance(ref, list) else [ref]:
                    lines.append(f'  "{r}" -> "{st.name}" [label="{slot}"];')
        return "\n".join(lines + ["}"])
    width = max(len(f"{s.name} ({s.kind})") for s in p.stages.values())
    out = []
    for st in p.stages.values():
        head = f"{st.name} ({st.kind})".ljust(width)
        ins = ", ".join(f"{slot}={'+'.join(r) if isinstance(r, list) else r}" for slot, r in st.inputs.items())
        out.append(f"{head}  <- {ins}" if ins else head)
    return "\n".join(out)


def plain(text: str) -> str:
    """Docstring markup as plain text: ``x`` and `x` -> x, :class:`a.b.C` -> C, a leading
    "Stage ``name``: " dropped (the name is already on the line above)."""
    import re

    text = re.sub(r"^Stage ``[\w-]+``:\s*", "", text)
    text = re.sub(r":[a-z]+:`~?(?:[\w.]+\.)?([\w]+)`", r"\1", text)
    text = re.sub(r"``([^`]+)``", r"\1", text)
    text = re.sub(r"`([^`]+)`", r"\1", text)
    return text


def stages_text(docs: list[dict[str, Any]]) -> None:
    for d in docs:
        _console().print(f"[bold]{d['name']}[/] (version {d['version']})")
        summary = (d["doc"] or "").strip().split("\n\n")[0]
        if summary:
            _console().print("  " + plain(" ".join(summary.split())), markup=False)
        if d["inputs"]:
            ins = ", ".join(f"{k}: {v['kind']}{'[]' if v['many'] else ''}{'?' if v['optional'] else ''}"
                            for k, v in d["inputs"].items())
            _console().print(f"  inputs: {ins}", markup=False)
        for k in d["config"]:
            default = "" if k["default"] is None else f" = {_fmt(k['default'])}"
            unit = f" [{k['unit']}]" if k["unit"] else ""
            _console().print(f"  {k['key']}: {k['type']}{default}{unit}", markup=False)
            if k["doc"]:
                _console().print(f"      {plain(k['doc'])}", markup=False, style="dim")
        _console().print()


def artifacts_table(rows: list[dict[str, Any]]) -> None:
    t = Table()
    for col in ("key", "stage", "name", "pipeline", "ended", "duration s", "size"):
        t.add_column(col)
    for r in rows:
        t.add_row(r["key"][:12], r["stage"], r.get("name", ""), r.get("pipeline", ""), r.get("ended", "")[:19],
                  f"{r.get('duration_s', 0):.2f}", _size(r["size_bytes"]))
    _console().print(t)


def memo_lines(sizes: dict[str, tuple[int, int]]) -> None:
    """One line per stage with memo entries: how many, their size (``artifacts gc`` removes those
    no kept artifact lists)."""
    for stage, (n, size) in sorted(sizes.items()):
        _console().print(f"memo of {stage}: {n} unit(s) shared across its artifacts, {_size(size)}", markup=False)


def verify_lines(results: list[tuple[str, str, list[str]]], units: list[tuple[str, str]], root: Path) -> None:
    """``ok`` or ``DAMAGED`` per artifact with every damaged file, then damaged checkpoints."""
    for key, stage, problems in results:
        if not problems:
            _console().print(f"ok       {key[:12]} {stage}", markup=False)
            continue
        _console().print(f"DAMAGED  {key[:12]} {stage} in {root / 'artifacts' / key}", style="bold red", markup=False)
        for problem in problems:
            _console().print(f"    {problem}", markup=False)
    for where, problem in units:
        _console().print(f"DAMAGED  checkpoint {where}: {problem}", style="bold red", markup=False)
    bad = sum(1 for _, _, p in results if p) + len(units)
    _console().print(f"{len(results)} artifact(s) verified, {bad} damaged" if bad else
                   f"{len(results)} artifact(s) verified, all intact", markup=False)


def _size(n: float) -> str:
    for unit in ("B", "kB", "MB", "GB"):
        if n < 1024 or unit == "GB":
            return f"{n:.0f} {unit}" if unit == "B" else f"{n:.1f} {unit}"
        n /= 1024
    return f"{n}"


def metrics_table(run: Path, metrics: dict[str, dict[str, float]]) -> None:
    t = Table(title=str(run), title_justify="left")
    for col in ("stage", "metric", "value"):
        t.add_column(col)
    for stage, ms in metrics.items():
        for k, v in ms.items():
            t.add_row(stage, k, _fmt(v))
    _console().print(t)


def diff_table(a: Path, b: Path, fa: dict[str, float], fb: dict[str, float]) -> None:
    t = Table()
    t.add_column("metric")
    t.add_column(f"A {a.name}")
    t.add_column(f"B {b.name}")
    t.add_column("B - A")
    for k in sorted(set(fa) | set(fb)):
        va, vb = fa.get(k), fb.get(k)
        delta = _fmt(vb - va) if va is not None and vb is not None else "-"
        style = "" if va == vb else "yellow"
        t.add_row(k, _fmt(va), _fmt(vb), f"[{style}]{delta}[/]" if style else delta)
    _console().print(t)


def check_table(run: Path, baseline: Path, rows: list[Any]) -> None:
    t = Table(title=f"{run} against {baseline}", title_justify="left")
    for col in ("metric", "baseline", "slack", "better", "run", "verdict"):
        t.add_column(col)
    for r in rows:
        t.add_row(r.metric, _fmt(r.baseline), _fmt(r.entry.slack()), r.entry.direction, _fmt(r.run),
                  f"[{_VERDICT_STYLE[r.verdict]}]{r.verdict}[/]")
    _console().print(t)
    bad = sum(r.failed for r in rows)
    _console().print(f"{len(rows)} metric(s), {bad} regression(s)" if bad else f"{len(rows)} metric(s), no regression")
