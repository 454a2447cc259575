"""The paper's reference numbers (``paper_table1.json``) and the comparison of a run against them.

The numbers live in the JSON file, not here; this module reads them and states, with numbers,
where measured results agree with the paper and where they do not.
"""

from __future__ import annotations

import json
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from functools import cache
from pathlib import Path
from typing import Any, Literal

import numpy as np

from armstone.evaluate.stats import MeanInterval, at_least, at_most, mean_interval, within

PAPER_FILE = Path(__file__).with_name("paper_table1.json")


@cache
def _load(path: str) -> dict[str, Any]:
    return json.loads(Path(path).read_text())


def paper_reference(path: str | Path = PAPER_FILE) -> dict[str, Any]:
    """The parsed reference file (a fresh copy each call)."""
    return json.loads(json.dumps(_load(str(path))))


@dataclass(frozen=True)
class MeasuredLayer:
    """One measured row: a layer of one run.

    Attributes
    ----------
    run : str
        Label of the run (e.g. its evaluation's name and key prefix).
    layer : int
        1-based, as the paper prints it.
    mode, localisation : str
        From the simulation's config (``hybrid``, ``external``...).
    metrics : dict
        The layer's metrics (``ee_mean_mm``, ``icp_mm``, ...).
    seed : int or None
        The simulation's seed: claims pair modes by seed (None: unknown, one group).
    """

    run: str
    layer: int
    mode: str
    localisation: str
    metrics: Mapping[str, float]
    seed: int | None = None

    def get(self, key: str) -> float:
        v = self.metrics.get(key)
        return float("nan") if v is None else float(v)


def paper_row(layer: int, mode: str, localisation: str, ref: Mapping[str, Any] | None = None) -> dict[str, Any] | None:
    """The Table I row of a (1-based) layer and mode, if the paper has one for that localisation."""
    ref = paper_reference() if ref is None else ref
    table = ref["table1"]
    if localisation != table["localisation"]:
        return None
    for row in table["rows"]:
        if row["layer"] == layer and row["mode"] == mode:
            return dict(row)
    return None


def _pct(measured: float, paper: float) -> float:
    return float(100.0 * (measured - paper) / paper) if paper else float("nan")


def table1_comparison(rows: Iterable[MeasuredLayer], ref: Mapping[str, Any] | None = None) -> list[dict[str, Any]]:
    """Measured Table I rows beside the paper's, with differences.

    Returns
    -------
    list of dict
        Per measured row: ``run, layer, mode, localisation, seed``, measured ``icp_mm, mean_mm,
        std_mm, max_mm``, the best-time-shift mean ``shift_mm`` at offset ``shift_s``, and when the paper has the row ``paper_<col>`` and ``diff_pct_<col>``
        (measured minus paper, in percent of the paper's value).
    """
    ref = paper_reference() if ref is None else ref
    out = []
    for r in rows:
        row: dict[str, Any] = {
            "run": r.run, "layer": r.layer, "mode": r.mode, "localisation": r.localisation,
            "icp_mm": r.get("icp_mm"), "mean_mm": r.get("ee_mean_mm"),
            "std_mm": r.get("ee_std_mm"), "max_mm": r.get("ee_max_mm"),
            "shift_mm": r.get("ee_shift_mean_mm"), "shift_s": r.get("ee_shift_s"), "seed": r.seed,
        }
        p = paper_row(r.layer, r.mode, r.localisation, ref)
        if p is not None:
            for col in ("icp_mm", "mean_mm", "std_mm", "max_mm"):
                row[f"paper_{col}"] = p[col]
                row[f"diff_pct_{col}"] = _pct(row[col], p[col])
        out.append(row)
    return out


Status = Literal["holds", "does not hold", "inconclusive", "not tested"]


@dataclass(frozen=True)
class Finding:
    """One of the paper's claims checked on this run (see :mod:`armstone.evaluate.stats`)."""

    id: str
    text: str
    source: str
    status: Status
    detail: str
    numbers: dict[str, float] = field(default_factory=dict)


def _by_seed(rows: Sequence[MeasuredLayer]) -> dict[int | None, list[MeasuredLayer]]:
    out: dict[int | None, list[MeasuredLayer]] = {}
    for r in rows:
        out.setdefault(r.seed, []).append(r)
    return dict(sorted(out.items(), key=lambda kv: (kv[0] is None, kv[0] if kv[0] is not None else 0)))


def _cell(rows: Sequence[MeasuredLayer], mode: str, key: str) -> dict[tuple[int, str], float]:
    """``(layer, localisation) -> value`` of one mode (duplicates averaged), finite values only."""
    acc: dict[tuple[int, str], list[float]] = {}
    for r in rows:
        if r.mode == mode and np.isfinite(r.get(key)):
            acc.setdefault((r.layer, r.localisation), []).append(r.get(key))
    return {k: float(np.mean(v)) for k, v in acc.items()}


def _finding(claim: Mapping[str, Any], status: Status, detail: str, iv: MeanInterval | None = None,
             **numbers: float) -> Finding:
    nums = dict(numbers)
    if iv is not None:
        nums |= {"n_seeds": float(iv.n), "mean": iv.mean, "lo": iv.lo, "hi": iv.hi}
    return Finding(claim["id"], claim["text"], claim["source"], status, detail, nums)


def _seeds_text(per_seed: Mapping[int | None, float], scale: float, unit: str) -> str:
    return ", ".join(f"seed {'?' if s is None else s}: {scale * v:.2f} {unit}".rstrip() for s, v in per_seed.items())


def _claim_hybrid(rows, claim) -> Finding:
    band = float(claim["band_mm"])
    per_seed: dict[int | None, float] = {}
    layers: set[int] = set()
    for seed, rs in _by_seed(rows).items():
        h, q = _cell(rs, "hybrid", "ee_mean_mm"), _cell(rs, "quadratic", "ee_mean_mm")
        common = sorted(set(h) & set(q))
        if common:
            per_seed[seed] = float(np.mean([h[k] - q[k] for k in common]))
            layers |= {k[0] for k in common}
    if not per_seed:
        return _finding(claim, "not tested", "This run has no layer simulated in both hybrid and quadratic mode.")
    iv = mean_interval(per_seed.values())
    status = at_most(iv, band)
    detail = (f"Hybrid minus quadratic mean EE error, paired by seed and layer (L{', L'.join(map(str, sorted(layers)))}), "
              f"averaged over the layers per seed: {iv.text('mm')}; {_seeds_text(per_seed, 1.0, 'mm')}. "
              f"Holds when the interval lies at or below +{band:g} mm ({claim['band_source']})")
    return _finding(claim, status, detail, iv, band_mm=band)


def _claim_barrier(rows, claim) -> Finding:
    key = "base_lag_turns_mean_m"
    band_m = 1e-3 * float(claim["band_mm"])
    per_seed: dict[int | None, float] = {}
    for seed, rs in _by_seed(rows).items():
        b = _cell(rs, "barrier", key)
        rivals = [_cell(rs, m, key) for m in ("quadratic", "hybrid")]
        diffs = [b[k] - max(r[k] for r in rivals if k in r) for k in sorted(b) if any(k in r for r in rivals)]
        if diffs:
            per_seed[seed] = float(np.mean(diffs))
    if not per_seed:
        return _finding(claim, "not tested", "This run has no barrier-only layer next to another mode on the same layer.")
    iv = mean_interval(per_seed.values())
    status = at_least(iv, band_m)
    detail = (f"Barrier-only base lag on turns minus the larger of the other modes', paired by seed and layer, "
              f"averaged over the layers per seed: {iv.text('mm', 1e3, 1)}; {_seeds_text(per_seed, 1e3, 'mm')}. "
              f"Holds when the interval lies at or above +{1e3 * band_m:g} mm ({claim['band_source']})")
    return _finding(claim, status, detail, iv, band_m=band_m)


def _claim_icp(rows, claim) -> Finding:
    per_seed: dict[int | None, float] = {}
    for seed, rs in _by_seed(rows).items():
        q = [r.get("icp_mm") / r.get("ee_mean_mm") for r in rs if np.isfinite(r.get("icp_mm")) and r.get("ee_mean_mm") > 0]
        if q:
            per_seed[seed] = float(np.median(q))
    if not per_seed:
        return _finding(claim, "not tested", "No layer has an ICP error.")
    limit = float(claim["ratio_max"])
    iv = mean_interval(per_seed.values())
    detail = (f"Median over layers of ICP / time-matched mean, per seed: {iv.text()}; {_seeds_text(per_seed, 1.0, '')}. "
              f"Holds when the interval lies at or below {limit:.2f} ({claim['ratio_source']})")
    return _finding(claim, at_most(iv, limit), detail, iv, ratio_max=limit)


def _claim_slam(rows, claim, ref) -> Finding:
    bound_mm = 1e3 * float(ref["slam_ee_bound_m"]["value"])
    per_seed = {seed: max(r.get("ee_max_mm") for r in slam) for seed, rs in _by_seed(rows).items()
                if (slam := [r for r in rs if r.localisation == "slam" and np.isfinite(r.get("ee_max_mm"))])}
    if not per_seed:
        return _finding(claim, "not tested", "This run has no SLAM-localised layer.")
    iv = mean_interval(per_seed.values())
    detail = (f"Largest EE error with SLAM, per seed: {iv.text('mm', 1.0, 1)}; {_seeds_text(per_seed, 1.0, 'mm')}. "
              f"Holds when the interval lies at or below the paper's {bound_mm:.0f} mm")
    return _finding(claim, at_most(iv, bound_mm), detail, iv, bound_mm=bound_mm)


def _claim_roll_pitch(rows, claim, ref) -> Finding:
    per_seed: dict[int | None, float] = {}
    for seed, rs in _by_seed(rows).items():
        vals = [0.5 * (r.get("roll_mean_rad") + r.get("pitch_mean_rad")) for r in rs
                if np.isfinite(r.get("roll_mean_rad")) and np.isfinite(r.get("pitch_mean_rad"))]
        if vals:
            per_seed[seed] = float(np.mean(vals))
    if not per_seed:
        return _finding(claim, "not tested", "No orientation was recorded.")
    paper = float(ref["roll_pitch_mean_rad"]["value"])
    f = float(claim["tolerance_factor"])
    iv = mean_interval(per_seed.values())
    detail = (f"Mean roll/pitch error per seed: {iv.text('mrad', 1e3, 1)}; {_seeds_text(per_seed, 1e3, 'mrad')}; "
              f"the paper's about {paper:.2f} rad. Holds when the interval lies within {1e3 * paper / f:.0f} to "
              f"{1e3 * paper * f:.0f} mrad (a factor of {f:g}: {claim['tolerance_source']})")
    return _finding(claim, within(iv, paper / f, paper * f), detail, iv, measured_rad=iv.mean, paper_rad=paper)


def check_claims(rows: Sequence[MeasuredLayer], ref: Mapping[str, Any] | None = None) -> list[Finding]:
    """Every claim of the reference file, checked on the measured rows."""
    ref = paper_reference() if ref is None else ref
    out = []
    for claim in ref["claims"]:
        cid = claim["id"]
        if cid == "hybrid_not_worse":
            out.append(_claim_hybrid(rows, claim))
        elif cid == "barrier_lags_on_turns":
            out.append(_claim_barrier(rows, claim))
        elif cid == "icp_well_below_mean":
            out.append(_claim_icp(rows, claim))
        elif cid == "slam_bounded":
            out.append(_claim_slam(rows, claim, ref))
        elif cid == "roll_pitch":
            out.append(_claim_roll_pitch(rows, claim, ref))
        else:
            raise ValueError(f"{PAPER_FILE.name}: no check is written for claim {cid!r}")
    return out
