"""armstone.reach: the reachability map of the arm and its inverse (base poses for a print point).

- :class:`ReachabilityMap` (``rm.npz``): RI grids of the ``all`` and ``print`` orientation sets,
  ``ri_at`` / ``ri_scalar`` lookups and ``sample_base_poses``;
- :func:`build_reachability_map` with :class:`MapSettings`;
- :func:`ik_agreement`: the map against direct IK on random print points.
"""

from __future__ import annotations

from typing import Any

__all__ = ["ReachabilityMap", "MapSettings", "build_reachability_map", "ik_agreement"]


def __getattr__(name: str) -> Any:
    """Everything loads on first use: the ``irm`` config block needs only ``map_settings``."""
    if name == "ReachabilityMap":
        from armstone.reach.map import ReachabilityMap

        return ReachabilityMap
    if name == "MapSettings":
        from armstone.reach.map_settings import MapSettings

        return MapSettings
    if name == "build_reachability_map":
        from armstone.reach.build import build_reachability_map

        return build_reachability_map
    if name == "ik_agreement":
        from armstone.reach.agreement import ik_agreement

        return ik_agreement
    raise AttributeError(f"module 'armstone.reach' has no attribute {name!r}")
