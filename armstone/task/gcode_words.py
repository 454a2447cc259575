"""The words of one G-code line (``G1 X10.5 Y-2.0e2 E0.3`` -> ``{"G": 1, "X": 10.5, ...}``).

Numbers may carry an exponent (``-2.0e2``, ``1.5E-3``) where the line separates its words with
spaces, as programs that print floats write them. In a compact line (``G1X10Y5E3``, no space
between words) an ``E`` always starts the extrusion word, as firmware reads it (Marlin's parser
never takes an exponent). An exponent must be a whole number followed by a space or the line's end.
"""

from __future__ import annotations

import math
import re

from armstone.errors import InputError

_NUM = r"[-+]?(?:\d+\.?\d*|\.\d+)"
_WORD = re.compile(rf"\s*([A-Za-z])\s*({_NUM})")
_WORD_EXP = re.compile(rf"\s*([A-Za-z])\s*({_NUM}(?:[eE][-+]?\d+(?=\s|$))?)")
_SPACED = re.compile(r"[\d.]\s+[A-Za-z]")

#: Largest coordinate or offset a print can have, metres (chosen here: 1 km; a number beyond it is
#: a typo or a corrupted file, and would make arcs and resampling allocate without end).
MAX_COORD_M = 1000.0


def first_word(code: str) -> re.Match[str] | None:
    """The line's first word (letter and number), or None."""
    return _WORD_EXP.match(code) if _SPACED.search(code) else _WORD.match(code)


def words(code: str, file: str, lineno: int) -> dict[str, float]:
    """Letter -> value of every word of a line (comments already removed).

    Raises
    ------
    InputError
        ``FILE:LINE:`` for text that is no word, a letter given twice, two commands on a line, or
        a number that is not finite.
    """
    pattern = _WORD_EXP if _SPACED.search(code) else _WORD
    out: dict[str, float] = {}
    pos = 0
    for m in pattern.finditer(code):
        gap = code[pos : m.start()].strip()
        if gap:
            raise InputError(f"cannot read {gap!r} in {code.strip()!r}", file=file, line=lineno)
        letter = m.group(1).upper()
        if letter in out and letter not in "GM":
            raise InputError(f"{letter} given twice in {code.strip()!r}", file=file, line=lineno)
        if letter in ("G", "M") and letter in out:
            raise InputError(f"two commands on one line: {code.strip()!r}", file=file, line=lineno)
        value = float(m.group(2))
        if not math.isfinite(value):
            raise InputError(f"{letter}{m.group(2)} is not a finite number", file=file, line=lineno)
        out[letter] = value
        pos = m.end()
    rest = code[pos:].strip()
    if rest:
        raise InputError(f"cannot read {rest!r} in {code.strip()!r}", file=file, line=lineno)
    return out
