"""Console lines to a stream that is not a terminal, written as rich writes them, without rich.

A warm no-op prints a dozen lines through :class:`armstone.pipeline.progress.Reporter`; rich's
import and console cost it about 98 M instructions (of 1,582 M, valgrind cachegrind). To a stream
that is not a terminal rich adds nothing to such a line but its newline: no colour, no wrapping
(``soft_wrap``), no markup (``markup=False``). This module writes those lines itself, and only
those: whenever rich might make any difference (a terminal, a variable that makes rich treat the
stream as one, a notebook, Windows, a line rich would change), the caller uses rich.
"""

from __future__ import annotations

import builtins
import os
import re
import sys
from typing import Any

#: What rich may change in a line printed with ``markup=False``: control characters (it strips
#: BEL, BS, VT, FF and CR, expands tabs), emoji codes (``:smile:``), trailing white space (cut
#: beyond the console's width). A line holding any of them goes through rich.
_RICH_TOUCHES = re.compile(r"[\x00-\x09\x0b-\x1f\x7f]|:\S*?:|\s(?:\n|$)")


def plain_stream(stream: Any) -> bool:
    """True when rich would treat ``stream`` as no terminal, decided without importing rich:
    ``stream.isatty()`` is false, no ``TTY_COMPATIBLE`` or ``FORCE_COLOR`` (which rich obeys), not
    IPython or IDLE (which rich handles apart) and not Windows. False means: ask rich."""
    if sys.platform == "win32" or "TTY_COMPATIBLE" in os.environ or "FORCE_COLOR" in os.environ:
        return False
    if hasattr(builtins, "get_ipython") or getattr(sys.stdin, "__module__", "").startswith("idlelib"):
        return False
    if hasattr(stream, "rich_proxied_file"):  # rich's own proxy of a stream under a live display
        return False
    isatty = getattr(stream, "isatty", None)
    try:
        return isatty is not None and not isatty()
    except ValueError:  # a closed stream: rich calls it no terminal and fails on the write
        return False


def plain_line(text: str) -> bool:
    """Whether rich would print ``text`` (``markup=False``) to a plain stream exactly as it is."""
    return _RICH_TOUCHES.search(text) is None


def write_line(stream: Any, text: str) -> None:
    """``text`` and a newline, flushed, as rich's console writes it; a closed pipe ends the
    process with exit code 1 and stdout on /dev/null, as rich's console does."""
    try:
        stream.write(text + "\n")
        stream.flush()
    except BrokenPipeError:
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        raise SystemExit(1) from None
