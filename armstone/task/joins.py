"""One continuous layer path from several pieces: the moves that join them extrude or travel.

A joining move extrudes when it stays inside the printable part of the slice and touches nothing
already printed (away from its two ends, which lie on the pieces it joins); otherwise it is a
travel move, flagged not extruding, that the nozzle makes lifted over the layer.
"""

from __future__ import annotations

from typing import Any

import numpy as np


def loop_starting_near(ring: np.ndarray, point: np.ndarray | None) -> np.ndarray:
    """A closed ring (k, 2) rolled to start at its vertex nearest ``point``, and closed again
    (the first vertex repeated at the end)."""
    if point is not None:
        ring = np.roll(ring, -int(np.argmin(np.linalg.norm(ring - point, axis=1))), axis=0)
    return np.vstack([ring, ring[:1]])


class PathJoiner:
    """Collects pieces of one layer's path in print order.

    Parameters
    ----------
    solid : shapely geometry
        Where extruding joins may run (the slice shrunk by half a bead).

    Attributes
    ----------
    future : list of shapely geometry
        What will be printed later in the layer (set by the caller): an extruding join must not
        cross it either.
    """

    def __init__(self, solid: Any) -> None:
        import shapely

        self.solid = solid
        shapely.prepare(solid)
        self.pieces: list[np.ndarray] = []
        self.flags: list[np.ndarray] = []
        self.printed: list[Any] = []
        self.future: list[Any] = []
        self.pos: np.ndarray | None = None
        self.joins_extruded = 0
        self.joins_travel = 0

    def can_extrude(self, a: np.ndarray, b: np.ndarray) -> bool:
        """Whether a straight move from ``a`` to ``b`` may extrude."""
        import shapely

        hop = shapely.LineString([a, b])
        if hop.length < 1e-12:
            return True
        if not self.solid.contains(hop):
            return False
        step = (b - a) / hop.length * min(1e-6, hop.length / 4)
        inner = shapely.LineString([a + step, b - step])
        others = self.printed + self.future
        return not bool(np.any(shapely.intersects(inner, np.asarray(others, dtype=object)))) if others else True

    def add(self, xy: np.ndarray, extrude_join: bool | None = None) -> None:
        """Append an extruding piece (m, 2), joined to the current position.

        ``extrude_join`` forces the join's flag (the caller has checked it); by default
        :meth:`can_extrude` decides.
        """
        import shapely

        xy = np.asarray(xy, dtype=float)
        if self.pos is None:
            self.pieces.append(xy)
        else:
            ext = self.can_extrude(self.pos, xy[0]) if extrude_join is None else extrude_join
            if np.linalg.norm(xy[0] - self.pos) > 1e-12:
                self.pieces.append(xy[:1])
                self.flags.append(np.array([ext]))
                self.joins_extruded += int(ext)
                self.joins_travel += int(not ext)
            self.pieces.append(xy[1:])
        self.flags.append(np.ones(len(xy) - 1, dtype=bool))
        if len(xy) >= 2:
            self.printed.append(shapely.LineString(xy))
        self.pos = xy[-1]

    def path(self) -> tuple[np.ndarray, np.ndarray]:
        """Vertices (m, 2) and per-segment extruding flags (m - 1,)."""
        return np.concatenate(self.pieces), np.concatenate(self.flags)
