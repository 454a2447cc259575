"""Scalar figures of a layer simulated with faults (:mod:`armstone.sim.recovery`), from its trace.

Only a layer whose trace's ``meta`` lists ``faults`` gets them, so a run without faults reports
what it always did.
"""

from __future__ import annotations

import math

import numpy as np

from armstone.sim.trace import SimTrace

#: The nozzle error before a stop and after a resume is averaged over this long, s (chosen here:
#: about 15 cm of bead at 3 cm/s, enough to see a disturbed stretch, short enough to be local).
EE_WINDOW_S = 5.0


def _ee_mean_mm(trace: SimTrace, t0: float, t1: float) -> float:
    sel = trace.extruding & (trace.t_s >= t0) & (trace.t_s < t1)
    return float(1e3 * trace.ee_error_m()[sel].mean()) if sel.any() else float("nan")


def fault_metrics(trace: SimTrace) -> dict[str, float]:
    """``faults``, ``fault_stops``, ``recoveries``, and for the first stop ``detected_after_s``,
    ``seam_s_m``, ``ee_before_mm``, ``ee_after_mm`` (mean nozzle error over :data:`EE_WINDOW_S` of
    extrusion before the stop and after printing resumed); ``extruding_outside_region_share``: the
    share of extruding samples whose true base is outside its region; per event ``i`` (its index in
    the config) ``fault<i>.detected``, ``fault<i>.detected_after_s`` and ``fault<i>.resumed``. Empty
    without ``meta["faults"]``."""
    meta = trace.meta
    if "faults" not in meta:
        return {}
    recs = list(meta.get("recoveries", []))
    nan = float("nan")
    on = trace.extruding
    out = {
        "faults": float(len(meta["faults"])),
        "fault_stops": float(len(recs)),
        "recoveries": float(sum(1 for r in recs if r.get("resumed"))),
        "extruding_outside_region_share": float(np.mean(trace.outside_region()[on])) if on.any() else 0.0,
        "detected_after_s": nan, "seam_s_m": nan, "ee_before_mm": nan, "ee_after_mm": nan,
    }
    for f in meta["faults"]:
        mine = [r for r in recs if r.get("fault") == f["index"]]
        out[f"fault{f['index']}.detected"] = float(bool(mine))
        out[f"fault{f['index']}.detected_after_s"] = float(mine[0]["detected_after_s"]) if mine else nan
        out[f"fault{f['index']}.resumed"] = float(any(r.get("resumed") for r in mine))
    if recs:
        r = recs[0]
        t_d = float(r["t_detect_s"])
        out["detected_after_s"] = float(r.get("detected_after_s", nan))
        out["ee_before_mm"] = _ee_mean_mm(trace, t_d - EE_WINDOW_S, t_d)
        if r.get("resumed"):
            t_r = float(r["t_resume_s"])
            out["seam_s_m"] = float(r["s_resume_m"])
            out["ee_after_mm"] = _ee_mean_mm(trace, t_r, t_r + EE_WINDOW_S)
    return {k: (float(v) if v is not None and math.isfinite(float(v)) else nan) for k, v in out.items()}
