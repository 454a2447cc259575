"""What tells a report's runs apart beyond their MPC mode and localisation: the print-aware options of a
simulation's config (issue 17), the form of Eq. 8's region constraint and the simulator's seed
(issue 13: the paper preset beside the default, a mode over seeds), each a facet with a readable value.

:func:`run_facets` reads them from a simulate artifact's resolved config, each missing key at its
domain default (an older simulation that had no such option ran it as the default does);
:func:`variant_labels` keeps, per run, the facets that differ between the runs of one report or from
the default, so ``hybrid / external`` becomes ``hybrid / external, flow fixed, retimed 0.01 m/s^2``
only where that says something.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

from armstone.control.settings import MPCSettings
from armstone.plan.retime_settings import RetimeSettings
from armstone.sim.extruder_settings import ExtruderSettings

#: Facet order in a label.
FACETS = ("clearance", "flow", "retime", "region_form", "seed")


def _clearance(on: bool) -> str:
    return "clearance on" if on else "clearance off"


def _flow(enabled: bool, flow: str) -> str:
    return f"flow {flow}" if enabled else "no extruder"


def _retime(enabled: bool, lateral_accel_mps2: float) -> str:
    return f"retimed {lateral_accel_mps2:g} m/s^2" if enabled else "constant speed"


def _region_form(form: str) -> str:
    return f"Eq. 8 {form.replace('_', '-')}"


def default_facets() -> dict[str, str]:
    """The facets of a simulation at every default (the seed has none here: it is shown only where
    the runs differ in it)."""
    ext, ret, mpc = ExtruderSettings(), RetimeSettings(), MPCSettings()
    return {"clearance": _clearance(mpc.print_clearance), "flow": _flow(ext.enabled, ext.flow),
            "retime": _retime(ret.enabled, ret.lateral_accel_mps2), "region_form": _region_form(mpc.region_form)}


def run_facets(sim_config: Mapping[str, Any]) -> dict[str, str]:
    """The facets of one simulation, from its resolved ``simulate`` config (a dict)."""
    ext, ret, defaults = ExtruderSettings(), RetimeSettings(), MPCSettings()
    mpc = sim_config.get("mpc") or {}
    e = sim_config.get("extruder") or {}
    r = sim_config.get("retime") or {}
    return {"clearance": _clearance(bool(mpc.get("print_clearance", defaults.print_clearance))),
            "flow": _flow(bool(e.get("enabled", ext.enabled)), str(e.get("flow", ext.flow))),
            "retime": _retime(bool(r.get("enabled", ret.enabled)),
                              float(r.get("lateral_accel_mps2", ret.lateral_accel_mps2))),
            "region_form": _region_form(str(mpc.get("region_form", defaults.region_form))),
            "seed": f"seed {sim_config.get('seed', 'unknown')}"}


def variant_labels(facets: Sequence[Mapping[str, str] | None]) -> list[str]:
    """Per run (its facets, or None when its simulation is not known), the facets worth naming in its
    label, joined by ``", "``: those whose value differs between the known runs, or from the default."""
    known = [f for f in facets if f is not None]
    default = default_facets()
    shown = [k for k in FACETS if len({f[k] for f in known}) > 1
             or (k in default and any(f[k] != default[k] for f in known))]
    return ["" if f is None else ", ".join(f[k] for k in shown) for f in facets]
