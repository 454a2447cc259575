"""Read slicer G-code (PrusaSlicer and Cura dialects) into per-layer nozzle paths.

Handled: G0/G1 moves, G2/G3 arcs in the XY plane (I/J centre offsets or R radius, helical Z),
G90/G91 (absolute/relative axes), M82/M83 (absolute/relative E), G92 (set position, E resets),
G20/G21 (inches/millimetres), G28 (homing: the named axes, or all, go to 0), retractions, layer
markers of both slicers (``;LAYER_CHANGE`` with ``;Z:``/``;HEIGHT:``, and ``;LAYER:n``) and their
feature types (``;TYPE:``), numbers with exponents (:mod:`armstone.task.gcode_words`). Travel
moves are kept and flagged as not extruding. Commands that do not move the nozzle (temperatures,
fans, ...) are skipped and counted.

Refused as ``FILE:LINE: what is wrong`` (:class:`armstone.errors.InputError`): a line that
cannot be read, a move below the floor or, once printing has started, below the first layer (by
more than ``z_tolerance_m``), a coordinate beyond any print, and a file cut short
(:mod:`armstone.task.gcode_checks`; with ``truncated="warn"`` its partial last layer is dropped
instead). Warned about, with line numbers: arcs whose start and end radii disagree by more than
``arc_radius_tolerance_m`` (drawn as a spiral from one radius to the other), and a file without
an end block.
"""

from __future__ import annotations

import math
import re
from collections import Counter
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from armstone.errors import InputError
from armstone.task.gcode_checks import declared_layers, is_end_line, truncation
from armstone.task.gcode_words import MAX_COORD_M, first_word, words

_MOTION = {"G0", "G1", "G2", "G3"}
_MACRO = re.compile(r"^[A-Za-z_]{2,}")
_MARKER = re.compile(r"^\s*;\s*(LAYER_CHANGE|LAYER:\s*-?\d)", re.MULTILINE | re.IGNORECASE)
_AXES = "XYZ"
#: Lines between progress reports.
_PROGRESS_EVERY = 20_000


@dataclass(frozen=True)
class GcodeChecks:
    """How strictly a G-code file is read.

    Attributes
    ----------
    arc_tolerance_m : float
        Largest distance between an arc and the chords that replace it, metres.
    arc_radius_tolerance_m : float
        An arc whose start and end radii differ by more than this is warned about, metres.
    z_tolerance_m : float
        A move below the floor (z = 0) or, after the first extrusion, below the first layer by
        more than this is refused, metres.
    truncated : str
        ``"refuse"`` a file cut short, or ``"warn"``: drop its cut line and partial last layer.
    """

    arc_tolerance_m: float = 1e-5
    arc_radius_tolerance_m: float = 5e-5
    z_tolerance_m: float = 1e-4
    truncated: str = "refuse"


@dataclass
class GcodeLayer:
    """One layer of a G-code program, in the file's frame (metres).

    Attributes
    ----------
    points_m : ndarray, shape (m, 3)
        Nozzle positions: the position when the layer began, then the end of every move.
    extruding : ndarray of bool, shape (m - 1,)
        The move into point ``i + 1`` extrudes.
    feature : ndarray of int, shape (m - 1,)
        Feature index per move (-1 when the file names none).
    z_m : float
        The layer's height as the slicer gives it (``;Z:``), or its extrusion height.
    height_m : float or None
        Layer thickness (``;HEIGHT:``, or the step from the layer below).
    first_line : int
        1-based line where the layer starts.
    lines : ndarray of int, shape (m,)
        The line each point comes from (the first: where the layer starts).
    """

    points_m: np.ndarray
    extruding: np.ndarray
    feature: np.ndarray
    z_m: float
    height_m: float | None
    first_line: int
    lines: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=np.int64))


@dataclass
class GcodeProgram:
    """Everything :func:`parse_gcode` read from a file.

    ``warnings`` holds ``(line, message)`` pairs (line 0: the whole file).
    """

    layers: list[GcodeLayer]
    feature_names: list[str]
    dialect: str
    skipped: Counter = field(default_factory=Counter)
    moves: int = 0
    retractions: int = 0
    arcs: int = 0
    dropped_layers: int = 0
    warnings: list[tuple[int, str]] = field(default_factory=list)
    arcs_off_radius: int = 0
    truncated_dropped: int = 0
    file: str = "<gcode>"


class _State:
    def __init__(self) -> None:
        self.pos = [0.0, 0.0, 0.0]  # physical position, metres (plain floats: this loop is hot)
        self.offset = [0.0, 0.0, 0.0]  # G92: logical = physical - offset
        self.e = 0.0
        self.scale = 1e-3  # G21 millimetres
        self.rel_axes = False
        self.rel_e = False
        self.motion = "G1"


def _arc_points(
    start: np.ndarray, end: np.ndarray, centre: np.ndarray, clockwise: bool, tol_m: float
) -> np.ndarray:
    """Points along an XY arc from ``start`` to ``end`` about ``centre`` (end included, start not).

    Where the start and end radii differ, the radius changes linearly with the angle (a spiral
    that meets both ends), so the path has no jump at the end.
    """
    r0 = start[:2] - centre
    r1 = end[:2] - centre
    rad0, rad1 = float(np.hypot(*r0)), float(np.hypot(*r1))
    radius = max(rad0, rad1)
    a0 = math.atan2(r0[1], r0[0])
    a1 = math.atan2(r1[1], r1[0])
    sweep = a1 - a0
    if clockwise:
        if sweep >= -1e-12:
            sweep -= 2 * math.pi
    elif sweep <= 1e-12:
        sweep += 2 * math.pi
    step = 2 * math.acos(max(-1.0, 1 - tol_m / radius)) if radius > tol_m else math.pi / 2
    n = max(1, int(math.ceil(abs(sweep) / step)))
    f = np.arange(1, n + 1) / n
    ang = a0 + sweep * f
    rad = rad0 + (rad1 - rad0) * f
    pts = np.empty((n, 3))
    pts[:, 0] = centre[0] + rad * np.cos(ang)
    pts[:, 1] = centre[1] + rad * np.sin(ang)
    pts[:, 2] = start[2] + (end[2] - start[2]) * f
    pts[-1] = end
    return pts


def _dialect(text_head: str) -> str:
    head = text_head.lower()
    if "prusaslicer" in head or "slic3r" in head or "superslicer" in head:
        return "prusaslicer"
    if "cura" in head or ";flavor:" in head:
        return "cura"
    return "unknown"


def parse_gcode(
    text: str,
    file: str = "<gcode>",
    arc_tolerance_m: float | None = None,
    checks: GcodeChecks = GcodeChecks(),
    on_progress: Callable[[int, int], None] | None = None,
) -> GcodeProgram:
    """Parse G-code text.

    Parameters
    ----------
    text : str
        The file's content.
    file : str
        Name used in messages.
    arc_tolerance_m : float, optional
        Overrides ``checks.arc_tolerance_m``.
    checks : GcodeChecks
    on_progress : callable, optional
        ``on_progress(lines_done, lines_total)`` every few thousand lines.

    Returns
    -------
    GcodeProgram

    Raises
    ------
    InputError
        ``FILE:LINE: ...`` for a line that cannot be read, a move below the floor or the first
        layer, a file cut short; ``FILE: ...`` when no move extrudes.
    """
    arc_tol = checks.arc_tolerance_m if arc_tolerance_m is None else arc_tolerance_m
    st = _State()
    features: list[str] = []
    feat_index: dict[str, int] = {}
    feature = -1
    skipped: Counter = Counter()
    warnings: list[tuple[int, str]] = []
    layers: list[GcodeLayer] = []
    cur: dict | None = None
    # with layer markers, moves before the first one (start G-code, purge lines) are not the print
    markers = _MARKER.search(text) is not None
    dropped = 0
    moves = retractions = arcs = 0
    radii = _ArcRadii(checks.arc_radius_tolerance_m)
    first_z: float | None = None  # height of the first extrusion inside a layer
    last_ext_line = 0
    end_block = False
    n_markers = 0

    def close_layer() -> None:
        nonlocal cur, dropped
        if cur is not None and len(cur["pts"]) > 1:
            flags = np.asarray(cur["ext"], dtype=bool)
            if flags.any():
                pts = np.asarray(cur["pts"])
                z = cur["z"] if cur["z"] is not None else float(pts[1:][flags, 2].max())
                layers.append(
                    GcodeLayer(pts, flags, np.asarray(cur["feat"], dtype=np.int64), z, cur["h"], cur["line"],
                               np.asarray(cur["lines"], dtype=np.int64))
                )
            else:
                dropped += 1
        cur = None

    def open_layer(lineno: int, z: float | None, h: float | None) -> None:
        nonlocal cur
        close_layer()
        cur = {"pts": [tuple(st.pos)], "ext": [], "feat": [], "z": z, "h": h, "line": lineno, "lines": [lineno]}

    lines = text.splitlines()
    total = len(lines)
    fragment = _unreadable_fragment(text, lines, file)
    if fragment is not None:  # a cut last line that does not parse: leave it to the truncation check
        lines = lines[:-1]
    for lineno, raw in enumerate(lines, start=1):
        if on_progress is not None and lineno % _PROGRESS_EVERY == 0:
            on_progress(lineno, total)
        code, _, comment = raw.partition(";")
        comment = comment.strip()
        if comment:
            up = comment.upper()
            if up == "LAYER_CHANGE" or up.startswith("LAYER:"):
                open_layer(lineno, None, None)
                n_markers += 1
            elif up.startswith("Z:") and cur is not None:
                cur["z"] = _number(comment[2:], file, lineno) * 1e-3
            elif up.startswith("HEIGHT:") and cur is not None:
                cur["h"] = _number(comment[7:], file, lineno) * 1e-3
            elif up.startswith("TYPE:"):
                name = comment[5:].strip()
                if name not in feat_index:
                    feat_index[name] = len(features)
                    features.append(name)
                feature = feat_index[name]
            if last_ext_line and is_end_line("", comment, None, None):
                end_block = True
        code = re.sub(r"\([^)]*\)", " ", code)
        code = code.split("*")[0].strip()  # RepRap checksum
        if not code or code == "%":
            continue
        if _MACRO.match(code):  # a firmware macro (EXCLUDE_OBJECT_START NAME=...)
            skipped[code.split()[0].upper()] += 1
            continue
        first = first_word(code)
        if first is None:
            raise InputError(f"cannot read {code!r}: a G-code line starts with a command letter", file=file, line=lineno)
        if first.group(1).upper() == "N":  # a line number: look at what follows
            code = code[first.end() :].strip()
            if not code:
                continue
            first = first_word(code)
            if first is None:
                raise InputError(f"cannot read {code!r} after the line number", file=file, line=lineno)
        if first.group(1).upper() == "M" and float(first.group(2)) not in (82.0, 83.0):
            mcode = f"M{float(first.group(2)):g}"
            skipped[mcode] += 1  # M117 text, M104 S..: nothing to do with the path
            if last_ext_line and not end_block:
                s_word = re.search(r"[Ss]\s*([-+]?\d+\.?\d*)", code[first.end() :])
                end_block = is_end_line(code, "", mcode, float(s_word.group(1)) if s_word else None)
            continue
        w = words(code, file, lineno)
        w.pop("N", None)  # line number
        if "G" in w:
            cmd = f"G{w['G']:g}"
        elif "M" in w:
            cmd = f"M{w['M']:g}"
        elif "T" in w and len(w) == 1:
            skipped["T"] += 1
            continue
        elif any(a in w for a in _AXES + "E"):
            cmd = st.motion  # modal motion
        else:
            skipped[code.split()[0].upper()] += 1
            continue
        if cmd in _MOTION:
            st.motion = cmd
            target = _target(st, w, file, lineno)
            de = _extrusion(st, w)
            moved = any(abs(a - b) > 1e-12 for a, b in zip(target, st.pos))
            if de < -1e-12:
                retractions += 1
            _check_height(target[2], first_z if moved and not end_block else None, checks, file, lineno)
            if cmd in ("G2", "G3"):
                pts = _arc_move(st, target, cmd, w, code, arc_tol, radii, file, lineno)
                arcs += 1
                moved = True
            else:
                pts = [tuple(target)]
            if moved:
                moves += 1
                if cur is None and not markers and de > 1e-12:
                    open_layer(lineno, None, None)
                elif cur is not None and not markers and de > 1e-12 and "zext" in cur:
                    if abs(target[2] - cur["zext"]) > 1e-7:  # extruding at a new height
                        open_layer(lineno, None, None)
                if cur is None:
                    skipped["before first layer"] += 1
                else:
                    extr = de > 1e-12
                    if extr:
                        cur["zext"] = target[2]
                        last_ext_line = lineno
                        end_block = False
                        if first_z is None:
                            first_z = min(p[2] for p in pts)
                    cur["pts"].extend(pts)
                    cur["ext"].extend([extr] * len(pts))
                    cur["feat"].extend([feature] * len(pts))
                    cur["lines"].extend([lineno] * len(pts))
            st.pos = target
        elif not _set_mode(st, cmd, w):
            skipped[cmd] += 1
    close_layer()
    if not layers:
        raise InputError(
            "no move extrudes (no G0-G3 move with a positive E); give a G-code file that prints something",
            file=file,
        )
    warnings[:0] = radii.first
    warnings += radii.summary()
    head = "\n".join(lines[:40])
    program = GcodeProgram(
        layers=layers,
        feature_names=features,
        dialect=_dialect(head),
        skipped=skipped,
        moves=moves,
        retractions=retractions,
        arcs=arcs,
        dropped_layers=dropped,
        warnings=warnings,
        arcs_off_radius=radii.count,
        file=file,
    )
    if fragment is not None and end_block:
        raise fragment  # a bad last line after a whole print: the line itself is wrong
    _check_whole(program, text, text.splitlines(), n_markers, end_block, checks)
    return program


def _target(st: _State, w: dict[str, float], file: str, lineno: int) -> list[float]:
    """The physical position a move's X, Y, Z words lead to (absolute or relative, G92 offsets)."""
    target = list(st.pos)
    for k, ax in enumerate(_AXES):
        if ax in w:
            v = w[ax] * st.scale
            target[k] = st.pos[k] + v if st.rel_axes else v + st.offset[k]
            if abs(target[k]) > MAX_COORD_M:
                raise InputError(
                    f"{ax} reaches {target[k]:.4g} m, beyond any print (|{ax}| <= {MAX_COORD_M:g} m); "
                    "fix the line (a typo, or a corrupted file?)",
                    file=file, line=lineno,
                )
    return target


def _extrusion(st: _State, w: dict[str, float]) -> float:
    """The filament a move's E word pushes (negative: a retraction), metres; updates ``st.e``."""
    if "E" not in w:
        return 0.0
    e = w["E"] * st.scale
    de = e if st.rel_e else e - st.e
    st.e = st.e + e if st.rel_e else e
    return de


def _check_height(z: float, first_z: float | None, checks: GcodeChecks, file: str, lineno: int) -> None:
    """Refuse a move below the floor, or below the first layer (``first_z``, None: not checked)."""
    if z < -checks.z_tolerance_m:
        raise InputError(
            f"this move goes to z = {z * 1e3:.3f} mm, below the floor (z = 0, bed level) by more than "
            f"source.z_tolerance_m ({checks.z_tolerance_m * 1e3:g} mm): the nozzle would hit the floor; "
            "fix the file (a G91 relative move or a Z offset?)",
            file=file, line=lineno,
        )
    if first_z is not None and z < first_z - checks.z_tolerance_m:
        raise InputError(
            f"this move goes to z = {z * 1e3:.3f} mm, below the first layer (z = {first_z * 1e3:.3f} mm) "
            f"by more than source.z_tolerance_m ({checks.z_tolerance_m * 1e3:g} mm): the nozzle would run "
            "into the print; fix the file",
            file=file, line=lineno,
        )


class _ArcRadii:
    """Arcs whose start and end radii disagree by more than the tolerance: the first is warned
    about at its line, the count and the worst at the end."""

    def __init__(self, tolerance_m: float) -> None:
        self.tolerance_m = tolerance_m
        self.count = 0
        self.worst = (0.0, 0)  # disagreement, line
        self.first: list[tuple[int, str]] = []

    def note(self, r0: float, r1: float, lineno: int) -> None:
        if abs(r1 - r0) <= self.tolerance_m:
            return
        self.count += 1
        if abs(r1 - r0) > self.worst[0]:
            self.worst = (abs(r1 - r0), lineno)
        if self.count == 1:
            self.first.append((lineno, f"arc radii disagree: {r0 * 1e3:.3f} mm at the start, {r1 * 1e3:.3f} mm "
                                       f"at the end (more than source.arc_radius_tolerance_m, "
                                       f"{self.tolerance_m * 1e3:g} mm); drawn as a spiral between them"))

    def summary(self) -> list[tuple[int, str]]:
        if self.count <= 1:
            return []
        return [(self.worst[1], f"{self.count} arcs in all have radii that disagree, by up to "
                                f"{self.worst[0] * 1e3:.3f} mm (this line)")]


def _arc_move(st: _State, target: list[float], cmd: str, w: dict[str, float], code: str, arc_tol: float,
              radii: _ArcRadii, file: str, lineno: int) -> list[tuple[float, float, float]]:
    """The points of a G2/G3 arc from ``st.pos`` to ``target`` (I/J centre offsets or R radius)."""
    start, end = np.asarray(st.pos), np.asarray(target)
    if "R" in w:
        centre = _centre_from_radius(start, end, w["R"] * st.scale, cmd == "G2", file, lineno)
    elif "I" in w or "J" in w:
        centre = start[:2] + np.array([w.get("I", 0.0), w.get("J", 0.0)]) * st.scale
    else:
        raise InputError(f"{cmd} needs I/J or R: {code.strip()!r}", file=file, line=lineno)
    r0 = float(np.hypot(*(start[:2] - centre)))
    r1 = float(np.hypot(*(end[:2] - centre)))
    if max(r0, r1) > MAX_COORD_M:
        raise InputError(f"arc radius {max(r0, r1):.4g} m is beyond any print; fix the line",
                         file=file, line=lineno)
    if r0 < 1e-9:
        raise InputError(f"{cmd} starts at its own centre (I and J are 0): no arc; fix the line",
                         file=file, line=lineno)
    radii.note(r0, r1, lineno)
    return [tuple(p) for p in _arc_points(start, end, centre, cmd == "G2", arc_tol).tolist()]


def _set_mode(st: _State, cmd: str, w: dict[str, float]) -> bool:
    """Apply a command that changes the parser's state, not the path (G90/G91, M82/M83, G20/G21, G92,
    G28); False for any other command (skipped). G28 counts as skipped too: it returns False."""
    if cmd == "G90":
        st.rel_axes, st.rel_e = False, False
    elif cmd == "G91":
        st.rel_axes, st.rel_e = True, True
    elif cmd == "M82":
        st.rel_e = False
    elif cmd == "M83":
        st.rel_e = True
    elif cmd == "G20":
        st.scale = 25.4e-3
    elif cmd == "G21":
        st.scale = 1e-3
    elif cmd == "G92":
        named = [ax for ax in _AXES if ax in w]
        for k, ax in enumerate(_AXES):
            if ax in w:
                st.offset[k] = st.pos[k] - w[ax] * st.scale
        if "E" in w:
            st.e = w["E"] * st.scale
        if not named and "E" not in w:
            st.offset[:] = st.pos
            st.e = 0.0
    elif cmd == "G28":
        axes = [k for k, ax in enumerate(_AXES) if ax in w] or [0, 1, 2]
        for k in axes:
            st.pos[k] = 0.0
            st.offset[k] = 0.0
        return False  # homing is counted with the skipped commands, as before
    else:
        return False
    return True


def _unreadable_fragment(text: str, lines: list[str], file: str) -> InputError | None:
    """The error a last line without a newline raises when read, or None (it reads, or is whole)."""
    if not lines or text.endswith(("\n", "\r")):
        return None
    code = re.sub(r"\([^)]*\)", " ", lines[-1].partition(";")[0]).split("*")[0].strip()
    if not code or code == "%" or _MACRO.match(code):
        return None
    try:
        if first_word(code) is None:
            raise InputError(f"cannot read {code!r}: a G-code line starts with a command letter", file=file,
                             line=len(lines))
        words(code, file, len(lines))
    except InputError as exc:
        return exc
    return None


def _extruded_m(layer: GcodeLayer) -> float:
    seg = np.linalg.norm(np.diff(layer.points_m, axis=0), axis=1)
    return float(seg[layer.extruding].sum())


def _check_whole(program: GcodeProgram, text: str, lines: list[str], n_markers: int, end_block: bool,
                 checks: GcodeChecks) -> None:
    """Refuse (or, with ``truncated="warn"``, trim) a file cut short; warn when no end block."""
    last = len(lines)
    while last > 1 and not lines[last - 1].strip():
        last -= 1
    layers = program.layers
    found = n_markers if n_markers else len(layers)
    cut, note = truncation(
        ends_with_newline=text.endswith(("\n", "\r")),
        last_line=last,
        last_text=lines[last - 1] if lines else "",
        end_block=end_block,
        layers_found=found,
        layers_declared=declared_layers("\n".join(lines[:200])),
        last_extruded_m=_extruded_m(layers[-1]),
        below_extruded_m=_extruded_m(layers[-2]) if len(layers) > 1 else None,
        last_layer_line=layers[-1].first_line,
    )
    if note:
        program.warnings.append((last, note))
    if cut is None:
        return
    if checks.truncated != "warn" or len(layers) < 2:
        keep = "" if len(layers) < 2 else (
            f", or set source.truncated: warn to print the {len(layers) - 1} whole layer(s) before line "
            f"{cut.last_layer_line}"
        )
        raise InputError(
            f"the file looks cut short (truncated): {cut.why}; its last layer starts at line {cut.last_layer_line}. "
            f"Export or copy it again{keep}",
            file=program.file, line=cut.line,
        )
    program.warnings.append((cut.line, f"the file looks cut short (truncated): {cut.why}; its last layer (from line "
                                       f"{cut.last_layer_line}) is left out (source.truncated: warn)"))
    program.layers = layers[:-1]
    program.truncated_dropped = 1


def _number(text: str, file: str, lineno: int) -> float:
    try:
        v = float(text.strip())
    except ValueError:
        raise InputError(f"expected a number, got {text.strip()!r}", file=file, line=lineno) from None
    if not math.isfinite(v):
        raise InputError(f"expected a finite number, got {text.strip()!r}", file=file, line=lineno)
    return v


def _centre_from_radius(
    start: np.ndarray, end: np.ndarray, radius: float, clockwise: bool, file: str, lineno: int
) -> np.ndarray:
    """Arc centre for the R form: negative R picks the arc longer than a half-turn."""
    chord = end[:2] - start[:2]
    d = float(np.hypot(*chord))
    if d < 1e-12:
        raise InputError("an R-form arc needs distinct start and end points", file=file, line=lineno)
    if abs(radius) < d / 2 - 1e-9:
        raise InputError(
            f"arc radius {abs(radius) * 1e3:.3f} mm is shorter than half the chord ({d * 500:.3f} mm)",
            file=file,
            line=lineno,
        )
    h = math.sqrt(max(0.0, radius * radius - d * d / 4))
    mid = start[:2] + chord / 2
    left = np.array([-chord[1], chord[0]]) / d
    # the centre lies to the right of the chord for a short clockwise arc
    sign = -1.0 if clockwise else 1.0
    if radius < 0:
        sign = -sign
    return mid + sign * h * left


def read_gcode(
    path: str | Path,
    arc_tolerance_m: float | None = None,
    checks: GcodeChecks = GcodeChecks(),
    on_progress: Callable[[int, int], None] | None = None,
) -> GcodeProgram:
    """:func:`parse_gcode` on a file."""
    p = Path(path)
    try:
        data = p.read_bytes()
    except OSError as exc:
        raise InputError(f"cannot read the G-code file: {exc.strerror}", file=str(p)) from None
    try:
        text = data.decode("utf-8", errors="strict")
    except UnicodeDecodeError as exc:
        raise InputError(f"not a text file (byte {exc.start} is not UTF-8); give a G-code file", file=str(p)) from None
    if "\x00" in text:
        raise InputError(f"not a text file (byte {text.index(chr(0))} is NUL); give a G-code file", file=str(p))
    return parse_gcode(text, file=str(p), arc_tolerance_m=arc_tolerance_m, checks=checks, on_progress=on_progress)
