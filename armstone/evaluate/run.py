"""A whole run: every layer evaluated, consecutive layers registered, and a run-level summary."""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from dataclasses import dataclass

import numpy as np

from armstone.evaluate.layer import EvaluationParams, ExecutedLayer, LayerEvaluation, ReferencePath, evaluate_layer
from armstone.evaluate.print_quality import LayerRegistration, layer_registration

#: Run-level metrics: name -> (per-layer metric, how layers combine, weight).
_SUMMARY: dict[str, tuple[str, str, str | None]] = {
    "ee_mean_mm": ("ee_mean_mm", "mean", "samples"),
    "ee_max_mm": ("ee_max_mm", "max", None),
    "icp_mm": ("icp_mm", "mean", "samples"),
    "icp_max_mm": ("icp_max_mm", "max", None),
    "roll_mean_rad": ("roll_mean_rad", "mean", "samples"),
    "pitch_mean_rad": ("pitch_mean_rad", "mean", "samples"),
    "base_dev_mean_m": ("base_dev_mean_m", "mean", "duration_s"),
    "base_dev_max_m": ("base_dev_max_m", "max", None),
    "base_lag_turns_mean_m": ("base_lag_turns_mean_m", "mean", "duration_s"),
    "region_outside_share": ("region_outside_share", "mean", "duration_s"),
    "region_excess_max_xy_m": ("region_excess_max_xy_m", "max", None),
    "loc_err_max_m": ("loc_err_max_m", "max", None),
    "s_covered_share": ("s_covered_share", "min", None),
    "misalign_mean_mm": ("misalign_mean_mm", "mean", None),
    "misalign_max_mm": ("misalign_max_mm", "max", None),
    "solve_time_median_ms": ("solve_time_median_ms", "mean", None),
}


@dataclass
class RunEvaluation:
    """Result of :func:`evaluate_run`.

    Attributes
    ----------
    layers : dict
        Layer index (0-based) -> :class:`LayerEvaluation`.
    registration : dict
        Upper layer index -> its :class:`LayerRegistration` on the layer below (when both ran).
    summary : dict
        Run-level metrics (see ``_SUMMARY``), plus ``layers``.
    """

    layers: dict[int, LayerEvaluation]
    registration: dict[int, LayerRegistration]
    summary: dict[str, float]

    def flat_metrics(self) -> dict[str, float]:
        """``layer<L>.<metric>`` for every layer, and the run summary unprefixed.

        A measure that is undefined on this run (NaN: no region known, no line spacing to measure)
        is left out rather than reported, so a baseline never holds a NaN.
        """
        out: dict[str, float] = {}
        for idx in sorted(self.layers):
            out |= {f"layer{idx}.{k}": float(v) for k, v in sorted(self.layers[idx].metrics.items())}
        out |= {k: float(v) for k, v in sorted(self.summary.items())}
        return {k: v for k, v in out.items() if not np.isnan(v)}


def summarise(layer_metrics: Mapping[int, Mapping[str, float]]) -> dict[str, float]:
    """Combine per-layer metrics into run-level ones (weighted means, maxima, minima).

    Layers lacking a metric, or with a NaN, do not take part in it.
    """
    out: dict[str, float] = {"layers": float(len(layer_metrics))}
    for name, (key, how, weight) in _SUMMARY.items():
        vals, wts = [], []
        for m in layer_metrics.values():
            v = m.get(key)
            if v is None or not np.isfinite(v):
                continue
            vals.append(float(v))
            wts.append(float(m.get(weight, 1.0)) if weight else 1.0)
        if not vals:
            continue
        a, w = np.asarray(vals), np.asarray(wts)
        if how == "mean":
            out[name] = float((a * w).sum() / w.sum()) if w.sum() > 0 else float(a.mean())
        elif how == "max":
            out[name] = float(a.max())
        else:
            out[name] = float(a.min())
    if "roll_mean_rad" in out and "pitch_mean_rad" in out:
        out["roll_pitch_mean_rad"] = 0.5 * (out["roll_mean_rad"] + out["pitch_mean_rad"])
    return out


def evaluate_run(
    layers: Iterable[tuple[int, ReferencePath, ExecutedLayer]],
    params: EvaluationParams,
    *,
    registration_radius_m: float,
) -> RunEvaluation:
    """Evaluate every layer of a run and how each sits on the one below.

    Parameters
    ----------
    layers : iterable of (int, ReferencePath, ExecutedLayer)
        Layer index (0-based), design path and executed record; consumed one at a time, so a
        generator that loads each record when asked keeps one layer's record in memory.
    params : EvaluationParams
    registration_radius_m : float
        See :func:`armstone.evaluate.print_quality.layer_registration`.

    Returns
    -------
    RunEvaluation
    """
    evals: dict[int, LayerEvaluation] = {}
    for idx, ref, exe in layers:
        if idx in evals:
            raise ValueError(f"layer {idx} given twice")
        evals[idx] = evaluate_layer(ref, exe, params)
    return finish_run(evals, registration_radius_m=registration_radius_m)


def finish_run(evals: Mapping[int, LayerEvaluation], *, registration_radius_m: float) -> RunEvaluation:
    """The run from its layers' evaluations (each made apart, :func:`evaluate_layer`): how each layer
    sits on the one below, and the summary. As :func:`evaluate_run` after its layers."""
    evals = dict(sorted(evals.items()))
    registration: dict[int, LayerRegistration] = {}
    for idx, ev in evals.items():
        below = evals.get(idx - 1)
        if below is None or ev.paired.index.size == 0 or below.paired.index.size == 0:
            continue
        reg = layer_registration(below.paired.ref_xyz, below.paired.exec_xyz, ev.paired.ref_xyz,
                                 ev.paired.exec_xyz, match_radius_m=registration_radius_m)
        registration[idx] = reg
        ev.metrics |= reg.metrics()
    summary = summarise({idx: ev.metrics for idx, ev in evals.items()})
    return RunEvaluation(layers=evals, registration=registration, summary=summary)
