"""The report's print-aware section: the arm's clearance to what it printed, and the bead's width.

The numbers are the simulation's per-layer metrics (``layer<L>.print_*``, :mod:`armstone.sim.print_clearance`;
``layer<L>.bead_width_*``, :mod:`armstone.sim.extrusion`, when the run modelled the extruder).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

from armstone.viz.report_data import RunView
from armstone.viz.report_html import esc, fmt, short, table

#: (metric of layer<L>., column header, decimals)
CLEARANCE = (
    ("print_clearance_min_mm", "min clearance (mm)", 2),
    ("print_penetration_max_mm", "max penetration (mm)", 2),
    ("print_penetration_share", "nozzle inside (share of time)", 4),
    ("print_clearance_nozzle_min_mm", "nozzle tip min (mm)", 2),
    ("print_clearance_links_min_mm", "links min (mm)", 1),
)
BEAD = (
    ("bead_width_mean_mm", "bead width mean (mm)", 2),
    ("bead_width_std_mm", "std (mm)", 3),
    ("bead_width_min_mm", "min (mm)", 2),
    ("bead_width_max_mm", "max (mm)", 2),
    ("bead_under_share", "under-extruded > 20 %", 4),
    ("bead_over_share", "over-extruded > 20 %", 4),
)


def _layer_metrics(lv, sim_metrics: Mapping[str, Mapping[str, float]]) -> dict[str, float]:
    m = sim_metrics.get(lv.sim_key or "", {})
    prefix = f"layer{lv.index}."
    return {k[len(prefix):]: v for k, v in m.items() if k.startswith(prefix)}


def _setting(r: RunView, sim_key: str | None, block: str, key: str) -> str:
    """A simulation's resolved setting (``mpc.print_clearance``, ``extruder.flow``), ``-`` when unknown."""
    for k, cfg in zip(r.sim_keys, r.sim_configs):
        if k == sim_key and isinstance(cfg.get(block), dict) and key in cfg[block]:
            return fmt(cfg[block][key])
    return "-"


def print_checks_section(runs: Sequence[RunView], sim_metrics: Mapping[str, Mapping[str, float]]) -> str:
    """A table per layer of the clearance figures (and the bead widths where they were measured),
    with the simulation's MPC clearance switch and extruder flow beside them."""
    rows, bead_rows = [], []
    for r in runs:
        for lv in r.layers.values():
            m = _layer_metrics(lv, sim_metrics)
            if any(k in m for k, _, _ in CLEARANCE):
                rows.append([f"L{lv.number}", esc(r.label), _setting(r, lv.sim_key, "mpc", "print_clearance")]
                            + [fmt(m.get(k), d) for k, _, d in CLEARANCE] + [short(lv.sim_key or "")])
            if any(k in m for k, _, _ in BEAD):
                bead_rows.append([f"L{lv.number}", esc(r.label), _setting(r, lv.sim_key, "extruder", "flow")]
                                 + [fmt(m.get(k), d) for k, _, d in BEAD] + [short(lv.sim_key or "")])
    if not rows and not bead_rows:
        return ""
    out = ("<h2>Clearance to the print</h2><p>Signed distance of the true nozzle tip (every tick) and of the "
           "links' capsule proxies (at the contact-check rate) to the material printed before that moment: the "
           "layers below as laid and this layer so far; negative inside. Penetration: how deep anything went "
           "into it (0: nothing entered). Distances beyond 50 mm are not searched.</p>")
    out += table(["layer", "run", "MPC clearance"] + [h for _, h, _ in CLEARANCE] + ["simulation"], rows, left=3)
    if bead_rows:
        out += ("<h2>Bead width</h2><p>The deposited bead's width from the extruder's flow over the true nozzle "
                "speed, along the extruded path, against the design width; under- and over-extruded: share of the "
                "path more than 20 % narrower or wider.</p>"
                + table(["layer", "run", "flow"] + [h for _, h, _ in BEAD] + ["simulation"], bead_rows, left=3))
    return out
