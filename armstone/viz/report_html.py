"""HTML pieces of the report: one self-contained page (inline CSS, relative PNGs, one inline script: the 3D view)."""

from __future__ import annotations

import json
import math
from collections.abc import Iterable, Sequence
from html import escape
from typing import Any

CSS = """
body { font-family: "DejaVu Sans", "Helvetica Neue", Arial, sans-serif; margin: 2em auto; max-width: 70em;
       color: #222; line-height: 1.4; padding: 0 1em; }
h1 { font-size: 1.6em; } h2 { font-size: 1.3em; border-bottom: 1px solid #ccc; margin-top: 2em; }
h3 { font-size: 1.1em; }
table { border-collapse: collapse; margin: 0.8em 0; font-size: 0.85em; }
th, td { border: 1px solid #ccc; padding: 0.25em 0.5em; text-align: right; }
th { background: #f2f2f2; } td.l, th.l { text-align: left; }
td.bad { background: #fde0dc; } td.good { background: #e3f4e1; } td.na { color: #888; }
code, pre { font-family: "DejaVu Sans Mono", Menlo, monospace; font-size: 0.85em; }
pre { background: #f7f7f7; padding: 0.6em; overflow-x: auto; }
figure { margin: 1.2em 0; } figure img { max-width: 100%; border: 1px solid #ddd; }
figcaption { font-size: 0.85em; color: #444; margin-top: 0.3em; }
.status-holds { color: #1a7f37; font-weight: bold; } .status-does-not-hold { color: #c62828; font-weight: bold; }
.status-not-tested { color: #777; font-weight: bold; } .status-inconclusive { color: #b26a00; font-weight: bold; }
.note { background: #fff8e1; border-left: 4px solid #f0b400; padding: 0.5em 0.8em; }
details { margin: 0.4em 0; } summary { cursor: pointer; }
.scroll { overflow-x: auto; max-width: 100%; }
td { white-space: nowrap; } td.l { white-space: normal; }
table.run-header { font-size: 0.85em; margin-top: 0; } table.run-header th { text-align: left; }
table.run-header td { text-align: left; white-space: normal; word-break: break-all; }
ul.anomalies li { margin: 0.2em 0; } p.ok { color: #1a7f37; }
"""


def esc(text: Any) -> str:
    """HTML-escaped ``str(text)``."""
    return escape(str(text), quote=True)


def fmt(value: Any, digits: int = 2) -> str:
    """A number for a table: fixed digits, ``-`` for missing or NaN, ints without decimals."""
    if value is None:
        return "-"
    if isinstance(value, bool):
        return "yes" if value else "no"
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        if not math.isfinite(value):
            return "-"
        return f"{value:.{digits}f}"
    return esc(value)


def short(key: str | None) -> str:
    """A key shown in tables: its first 12 hex digits, the full key on hover."""
    if not key:
        return "-"
    return f'<code title="{esc(key)}">{esc(key[:12])}</code>'


def table(headers: Sequence[str], rows: Iterable[Sequence[str]], left: int = 1) -> str:
    """A table of pre-rendered cells; the first ``left`` columns are left-aligned.

    A cell may be given as ``(html, css_class)`` to colour it.
    """
    out = ['<div class="scroll"><table><thead><tr>']
    out += [f'<th class="{"l" if k < left else ""}">{h}</th>' for k, h in enumerate(headers)]
    out.append("</tr></thead><tbody>")
    for row in rows:
        out.append("<tr>")
        for k, cell in enumerate(row):
            html, cls = cell if isinstance(cell, tuple) else (cell, "")
            classes = " ".join(c for c in ("l" if k < left else "", cls) if c)
            out.append(f'<td class="{classes}">{html}</td>' if classes else f"<td>{html}</td>")
        out.append("</tr>")
    out.append("</tbody></table></div>")
    return "".join(out)


def figure_html(src: str, caption: str) -> str:
    """A figure with a relative image and its caption (escaped)."""
    return f'<figure><img src="{esc(src)}" alt="{esc(caption)}"><figcaption>{esc(caption)}</figcaption></figure>'


def config_block(title: str, config: Any) -> str:
    """A collapsed block with a config as sorted, indented JSON."""
    body = json.dumps(config, indent=2, sort_keys=True, default=str)
    return f"<details><summary>{title}</summary><pre>{esc(body)}</pre></details>"


def page(title: str, sections: Sequence[str]) -> str:
    """The whole document."""
    return ("<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">"
            f"<title>{esc(title)}</title><style>{CSS}</style></head><body>"
            f"<h1>{esc(title)}</h1>" + "\n".join(sections) + "</body></html>\n")
