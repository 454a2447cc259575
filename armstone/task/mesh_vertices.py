"""A mesh file's vertices read directly (binary and ASCII STL, OBJ), for checks before trimesh loads.

Importing trimesh (with scipy) takes a second or two on a busy machine; the size check of
:mod:`armstone.task.sanity` needs only the vertices, which these formats give with one numpy call.
Other formats (PLY, ...) and files these readers do not understand give None: the caller loads the
mesh with trimesh and checks afterwards.
"""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np

_STL_VERTEX = re.compile(rb"^\s*vertex\s+(\S+)\s+(\S+)\s+(\S+)", re.MULTILINE)
_OBJ_VERTEX = re.compile(rb"^v\s+(\S+)\s+(\S+)\s+(\S+)", re.MULTILINE)


def _floats(matches: list[tuple[bytes, bytes, bytes]]) -> np.ndarray | None:
    if not matches:
        return None
    try:
        return np.array(matches, dtype=np.float64)
    except ValueError:
        return None


def read_vertices(path: str | Path) -> np.ndarray | None:
    """Vertices (n, 3) of an STL or OBJ file as its numbers stand, or None when not read here.

    A binary STL is recognised by its size (84 bytes plus 50 per triangle); every triangle's
    three corners are returned (shared corners repeat, which a bounding box does not mind).
    """
    p = Path(path)
    suffix = p.suffix.lower()
    if suffix not in (".stl", ".obj"):
        return None
    try:
        data = p.read_bytes()
    except OSError:
        return None
    if suffix == ".stl":
        if len(data) >= 84:
            n = int(np.frombuffer(data, dtype="<u4", count=1, offset=80)[0])
            if len(data) == 84 + 50 * n and n > 0:
                rec = np.frombuffer(data, dtype=np.dtype([("f", "<f4", (12,)), ("a", "<u2")]), count=n, offset=84)
                return rec["f"][:, 3:].reshape(-1, 3).astype(np.float64)
        return _floats(_STL_VERTEX.findall(data))
    return _floats(_OBJ_VERTEX.findall(data))
