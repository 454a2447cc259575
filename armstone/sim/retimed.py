"""A layer's reference on a retimed clock (:mod:`armstone.plan.retime`): the print path's samples take
their new times, and the base reference and the feasible regions follow through ``s`` (each of their
times is mapped as the path sample it stands beside)."""

from __future__ import annotations

from dataclasses import replace
from typing import Any

from armstone.plan.retime import Retiming, retime_layer
from armstone.plan.retime_settings import RetimeSettings
from armstone.sim.session import LayerReference


def retimed_reference(ref: LayerReference, settings: RetimeSettings) -> tuple[LayerReference, Retiming]:
    """``ref`` with the nozzle slowed where the path turns (``settings``), and the retiming itself."""
    r = retime_layer(ref.xyz_m, ref.s_m, ref.t_s, settings)
    regions = None if ref.region_t_s is None else r.new_time(ref.region_t_s)
    return replace(ref, t_s=r.t_new_s, base_t_s=r.new_time(ref.base_t_s), region_t_s=regions), r


def retime_meta(settings: RetimeSettings) -> dict[str, Any]:
    """What the trace's ``meta`` records of a retimed layer (its ``retime`` entry): the limits. The
    extruder's fixed flow reads it (the flow then follows the reference's speed)."""
    return {"lateral_accel_mps2": settings.lateral_accel_mps2, "tangential_accel_mps2": settings.tangential_accel_mps2,
            "curvature_window_m": settings.curvature_window_m}
