"""What a reader should look at first: layers that stand out, joint-limit hits, region violations.

:func:`find_anomalies` compares each layer of a run with the run's other layers: a layer whose
base deviation or end-effector error is more than ``factor`` times the median of the others (and
above a floor that keeps millimetre noise quiet) is listed, as is any joint-limit hit the
simulation counted, any penetration of the nozzle or a link into the print, any time outside the
feasible region, and any layer that diverged.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from armstone.viz.report_data import RunView

#: Metric, its unit for the text, and the floor below which a layer is never "far from the others".
COMPARED = (
    ("base_dev_mean_m", "m", "mean base deviation", 0.005),
    ("base_dev_max_m", "m", "max base deviation", 0.01),
    ("ee_mean_mm", "mm", "mean EE error", 0.5),
    ("ee_max_mm", "mm", "max EE error", 2.0),
)


@dataclass(frozen=True)
class Anomaly:
    run: str
    layer: int  # as the paper numbers it, from 1
    kind: str  # "outlier" | "joint limit" | "penetration" | "region" | "diverged"
    text: str


def find_anomalies(runs: Sequence[RunView], sim_metrics: Mapping[str, Mapping[str, float]],
                   factor: float) -> list[Anomaly]:
    """Every anomaly of ``runs``, in run and layer order.

    Parameters
    ----------
    runs : sequence of RunView
    sim_metrics : mapping
        Simulation artifact key -> its metrics (``layer<L>.joint_limit_hits``).
    factor : float
        How many times the median of a run's other layers makes a layer stand out.
    """
    out: list[Anomaly] = []
    for r in runs:
        layers = list(r.layers.values())
        for lv in layers:
            m = lv.metrics
            if str(lv.status.get("status") or "complete") != "complete" or m.get("diverged"):
                out.append(Anomaly(r.label, lv.number, "diverged",
                                   f"diverged: {lv.status.get('message') or 'the layer stopped early'}"))
            if len(layers) >= 2:
                for key, unit, name, floor in COMPARED:
                    v = m.get(key)
                    others = [o.metrics.get(key) for o in layers if o is not lv]
                    others = [x for x in others if x is not None and np.isfinite(x)]
                    if v is None or not np.isfinite(v) or not others:
                        continue
                    med = float(np.median(others))
                    if v > floor and v > factor * med:
                        out.append(Anomaly(r.label, lv.number, "outlier",
                                           f"{name} {v:.3g} {unit}, {v / med:.1f}x the median of the other layers "
                                           f"({med:.3g} {unit})" if med > 0 else
                                           f"{name} {v:.3g} {unit}; the other layers have 0"))
            hits = sim_metrics.get(lv.sim_key or "", {}).get(f"layer{lv.index}.joint_limit_hits", 0.0)
            if hits and np.isfinite(hits) and hits > 0:
                out.append(Anomaly(r.label, lv.number, "joint limit", f"{int(hits)} joint-limit hit(s) in the simulation"))
            deep = sim_metrics.get(lv.sim_key or "", {}).get(f"layer{lv.index}.print_penetration_max_mm", 0.0)
            if deep and np.isfinite(deep) and deep > 0:
                out.append(Anomaly(r.label, lv.number, "penetration",
                                   f"the nozzle or a link entered the printed structure, up to {deep:.2f} mm deep"))
            share = m.get("region_outside_share")
            if share is not None and np.isfinite(share) and share > 0:
                excess = m.get("region_excess_max_xy_m")
                out.append(Anomaly(r.label, lv.number, "region",
                                   f"outside the feasible region {100 * share:.1f} % of the time"
                                   + (f", by up to {1e3 * excess:.0f} mm" if excess is not None and np.isfinite(excess) else "")))
    return out


def anomalies_section(anomalies: Sequence[Anomaly], factor: float) -> str:
    """The list at the top of the report (or a line saying there is none)."""
    from armstone.viz.report_html import esc

    rule = (f"a layer's base deviation or EE error above {factor:g}x the median of its run's other layers, any "
            "joint-limit hit, any penetration of the print, any time outside the feasible region, any divergence")
    if not anomalies:
        return f'<h2>Anomalies</h2><p class="ok">None found ({esc(rule)}).</p>'
    items = "".join(f"<li><b>{esc(a.run)}, layer {a.layer}</b> ({esc(a.kind)}): {esc(a.text)}</li>" for a in anomalies)
    return f'<h2>Anomalies</h2><p><small>Looked for: {esc(rule)}.</small></p><ul class="anomalies">{items}</ul>'
