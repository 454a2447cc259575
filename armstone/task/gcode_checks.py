"""Is a G-code file whole? Signs that it was cut short, and what the slicer said it would hold.

A slicer ends every file with an end block (motors off, heaters off, its statistics) and a
newline. A file cut in transfer or by a full disk ends mid-line, or at a line end but without the
end block, and its last layer is partial. Three signs are read:

- the last line has no newline (it may be a fragment: ``G1 X3`` of ``G1 X309.5 Y12``);
- no end block follows the last extruding move (:func:`is_end_line`);
- fewer layers than the header promises (Cura's ``;LAYER_COUNT:``), or, without an end block,
  a last layer that extrudes less than half of the one below it.
"""

from __future__ import annotations

import re
from dataclasses import dataclass

_END_COMMENT = re.compile(
    r"^\s*;\s*(end\b|end of|end_gcode|filament used|total filament|prusaslicer_config = end|"
    r"slic3r_config = end|superslicer_config = end|print end)",
    re.IGNORECASE,
)
_LAYER_COUNT = re.compile(r"^\s*;\s*LAYER_COUNT\s*:\s*(\d+)", re.IGNORECASE | re.MULTILINE)
#: Commands that only end blocks hold (motors off, program end).
_END_COMMANDS = {"M84", "M18", "M2", "M30"}
#: Commands that end blocks hold with S0 (hot end, bed and chamber heaters off).
_OFF_COMMANDS = {"M104", "M109", "M140", "M190", "M141"}
#: A last layer extruding less than this share of the layer below it, with no end block after it,
#: is taken as cut short (chosen here: slicers' top layers shrink gradually, a cut is abrupt).
SHORT_LAST_LAYER = 0.5


def is_end_line(code: str, comment: str, command: str | None, s_value: float | None) -> bool:
    """Whether a line belongs to an end block (after the last extrusion).

    Parameters
    ----------
    code, comment : str
        The line's code and its comment (after ``;``).
    command : str or None
        ``"M84"``, ``"G28"``, ... as read, or None.
    s_value : float or None
        The line's S word.
    """
    if comment and _END_COMMENT.match(";" + comment):
        return True
    if command in _END_COMMANDS:
        return True
    return command in _OFF_COMMANDS and s_value == 0.0


def declared_layers(head: str) -> int | None:
    """The layer count a file's header declares (Cura's ``;LAYER_COUNT:n``), or None."""
    m = _LAYER_COUNT.search(head)
    return int(m.group(1)) if m else None


@dataclass(frozen=True)
class Truncation:
    """Why a file looks cut short, and where.

    Attributes
    ----------
    line : int
        The line the file ends at (1-based).
    why : str
        What was seen.
    last_layer_line : int or None
        Where the last, partial layer starts (it is dropped when the file is accepted anyway).
    """

    line: int
    why: str
    last_layer_line: int | None


def truncation(
    ends_with_newline: bool,
    last_line: int,
    last_text: str,
    end_block: bool,
    layers_found: int,
    layers_declared: int | None,
    last_extruded_m: float | None,
    below_extruded_m: float | None,
    last_layer_line: int | None,
) -> tuple[Truncation | None, str | None]:
    """Read the signs (see the module's docstring).

    Returns
    -------
    truncated : Truncation or None
        The file was cut short (refuse it, or drop its partial end).
    note : str or None
        Something to warn about that is not proof of a cut (no end block after a whole line).
    """
    if layers_declared is not None and layers_found < layers_declared:
        return Truncation(
            last_line, f"the header declares {layers_declared} layers (;LAYER_COUNT) and the file holds "
            f"{layers_found}", last_layer_line
        ), None
    if not ends_with_newline and not end_block:
        return Truncation(
            last_line, f"the file ends mid-line ({last_text.strip()[:40]!r}, no newline) and no end block "
            "follows the last extrusion", last_layer_line
        ), None
    if not end_block:
        if last_extruded_m is not None and below_extruded_m and last_extruded_m < SHORT_LAST_LAYER * below_extruded_m:
            return Truncation(
                last_line, f"no end block follows the last extrusion and the last layer extrudes "
                f"{last_extruded_m:.2f} m, less than half of the {below_extruded_m:.2f} m of the layer below",
                last_layer_line,
            ), None
        return None, "no end block follows the last extrusion (motors off, heaters off): if the file was cut, " \
            "its last layer is incomplete"
    return None, None
