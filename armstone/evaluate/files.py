"""The evaluation's files: what the evaluate stage writes and the report reads, named here only.

Per layer ``layer<L>/``: ``paired.npz`` (design samples and the executed positions paired with
them), ``spacing.npz`` (line spacing), ``series.npz`` (time series for the figures), ``icp.npz``
(the alignment, when ICP ran) and, wall-clock, ``timings.npz`` (each MPC solve's wall time). For
the run: ``evaluation.json`` (labels, provenance, metrics per layer) and, wall-clock,
``timings.json``. A missing file or key raises :class:`armstone.errors.ArtifactContentError`
naming the evaluation, never a silent zero.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from armstone.errors import ArtifactContentError
from armstone.io.artifact_files import layer_dir, open_npz, read_json, require

if TYPE_CHECKING:
    from armstone.evaluate.layer import LayerEvaluation

PAIRED_KEYS = ("index", "ref_xyz", "exec_xyz", "aligned_xyz", "t_s")
SPACING_KEYS = ("index", "neighbour", "ref_m", "exec_m", "nominal_m", "bead_width_m")
#: The series the report draws: the layer's (:attr:`LayerEvaluation.series`) and the simulation's
#: decimated base and solve series that evaluate adds.
SERIES_KEYS = ("ee_t_s", "ee_err_m", "roll_rad", "pitch_rad", "base_t_s", "base_true", "base_ref",
               "region_r_minus", "region_r_plus", "solve_t_s", "iterations")
ICP_KEYS = ("ref2exec", "init", "distances_m", "index")
TIMINGS_KEYS = ("solve_time_s",)


@dataclass
class LayerEvaluationFiles:
    """The arrays of one evaluated layer, as stored.

    Attributes
    ----------
    layer : int
        0-based.
    paired, spacing, series : dict of ndarray
        With the keys :data:`PAIRED_KEYS`, :data:`SPACING_KEYS`, :data:`SERIES_KEYS`.
    solve_time_s : ndarray, shape (u,)
        Wall time of each MPC solve, s (a timings file: it differs from run to run).
    icp : dict of ndarray or None
        :data:`ICP_KEYS`; None when the layer had too few points to align.
    """

    FILES = {"paired": "paired.npz", "spacing": "spacing.npz", "series": "series.npz", "icp": "icp.npz",
             "timings": "timings.npz"}

    layer: int
    paired: dict[str, np.ndarray]
    spacing: dict[str, np.ndarray]
    series: dict[str, np.ndarray]
    solve_time_s: np.ndarray
    icp: dict[str, np.ndarray] | None = None

    @classmethod
    def from_evaluation(cls, layer: int, ev: LayerEvaluation, extra_series: dict[str, np.ndarray],
                        solve_time_s: np.ndarray) -> LayerEvaluationFiles:
        """The files of :class:`LayerEvaluation` ``ev``, its series joined by ``extra_series``."""
        p, sp = ev.paired, ev.spacing
        aligned = ev.icp.apply(p.exec_xyz) if ev.icp is not None else p.exec_xyz
        icp = (None if ev.icp is None else
               {"ref2exec": ev.icp.ref2exec, "init": ev.icp.init, "distances_m": ev.icp.distances_m, "index": p.index})
        return cls(
            layer=int(layer),
            paired={"index": p.index, "ref_xyz": p.ref_xyz, "exec_xyz": p.exec_xyz, "aligned_xyz": aligned, "t_s": p.t_s},
            spacing={"index": sp.index, "neighbour": sp.neighbour, "ref_m": sp.ref_m, "exec_m": sp.exec_m,
                     "nominal_m": np.asarray(sp.nominal_m), "bead_width_m": np.asarray(sp.bead_width_m)},
            series={**ev.series, **extra_series}, solve_time_s=np.asarray(solve_time_s), icp=icp,
        )

    def save(self, directory: str | Path) -> None:
        """Write the layer's files under ``directory / layer<L>``; icp first, as the stage always did."""
        folder = Path(directory) / layer_dir(self.layer)
        folder.mkdir(parents=True, exist_ok=True)
        parts = {} if self.icp is None else {"icp": (self.icp, ICP_KEYS)}
        parts |= {"paired": (self.paired, PAIRED_KEYS), "spacing": (self.spacing, SPACING_KEYS),
                  "series": (self.series, SERIES_KEYS), "timings": ({"solve_time_s": self.solve_time_s}, TIMINGS_KEYS)}
        for part, (arrays, keys) in parts.items():
            missing = [k for k in keys if k not in arrays]
            if missing:
                raise ValueError(f"layer {self.layer} {part}: missing {missing}")
            with (folder / self.FILES[part]).open("wb") as f:
                np.savez(f, **{k: np.asarray(v) for k, v in arrays.items()})

    @classmethod
    def load(cls, directory: str | Path, layer: int, what: str = "the evaluation") -> LayerEvaluationFiles:
        """Read layer ``layer`` of an evaluation written by :meth:`save`."""
        folder = Path(directory) / layer_dir(layer)
        label = f"{what}, layer {layer}"

        def part(name: str, keys: tuple[str, ...]) -> dict[str, np.ndarray]:
            if not (folder / cls.FILES[name]).is_file():
                raise ArtifactContentError(label, folder / cls.FILES[name], None, [])
            data = open_npz(folder / cls.FILES[name], label)
            return {k: data[k] for k in keys} | {k: data[k] for k in data if k not in keys}

        icp_path = folder / cls.FILES["icp"]
        return cls(
            layer=int(layer), paired=part("paired", PAIRED_KEYS), spacing=part("spacing", SPACING_KEYS),
            series=part("series", SERIES_KEYS), solve_time_s=part("timings", TIMINGS_KEYS)["solve_time_s"],
            icp=part("icp", ICP_KEYS) if icp_path.is_file() else None,
        )


def json_safe(obj: Any) -> Any:
    """NaN and infinities as ``null`` and numpy values as Python ones, so the JSON is strict."""
    if isinstance(obj, dict):
        return {str(k): json_safe(v) for k, v in obj.items()}
    if isinstance(obj, list | tuple):
        return [json_safe(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return json_safe(obj.tolist())
    if isinstance(obj, float | np.floating):
        return float(obj) if math.isfinite(obj) else None
    if isinstance(obj, np.generic):
        return obj.item()
    return obj


#: Keys of ``evaluation.json`` a reader relies on.
DOC_KEYS = ("format", "labels", "region_frame", "task", "simulate", "inputs", "layers", "registration", "summary")
DOC_FORMAT = "armstone.evaluation/1"
TIMINGS_FORMAT = "armstone.evaluation-timings/1"


@dataclass
class EvaluationDoc:
    """``evaluation.json`` (results) and ``timings.json`` (wall-clock) of an evaluation.

    Attributes
    ----------
    doc : dict
        :data:`DOC_KEYS`: ``labels`` (mode, localisation, ...), ``task`` and ``simulate`` (key and
        facts), ``layers`` (``"L"`` -> metrics, status, ``ref2exec``), ``summary``.
    timings : dict
        ``layers`` (``"L"`` -> wall-clock metrics) and ``summary``.
    """

    FILE = "evaluation.json"
    TIMINGS_FILE = "timings.json"

    doc: dict[str, Any]
    timings: dict[str, Any]

    def save(self, directory: str | Path) -> None:
        missing = [k for k in DOC_KEYS if k not in self.doc and k != "format"]
        if missing:
            raise ValueError(f"evaluation.json: missing {missing}")
        folder = Path(directory)
        doc = json_safe({**self.doc, "format": DOC_FORMAT})
        (folder / self.FILE).write_text(json.dumps(doc, indent=2, sort_keys=True) + "\n")
        body = json_safe({"format": TIMINGS_FORMAT, "layers": self.timings.get("layers", {}),
                          "summary": self.timings.get("summary", {})})
        (folder / self.TIMINGS_FILE).write_text(json.dumps(body, indent=2, sort_keys=True) + "\n")

    @classmethod
    def load(cls, directory: str | Path, what: str = "the evaluation") -> EvaluationDoc:
        folder = Path(directory)
        doc = read_json(folder / cls.FILE, what)
        for key in DOC_KEYS:
            require(doc, key, what, folder / cls.FILE)
        if doc["format"] != DOC_FORMAT:
            raise ArtifactContentError(what, folder / cls.FILE, f"format {DOC_FORMAT}", [str(doc["format"])])
        for L, entry in doc["layers"].items():
            for key in ("metrics", "status"):
                require(entry, key, f"{what}, layer {L}", folder / cls.FILE)
        timings = read_json(folder / cls.TIMINGS_FILE, what)
        for key in ("layers", "summary"):
            require(timings, key, what, folder / cls.TIMINGS_FILE)
        return cls(doc, timings)

    def layers(self) -> list[int]:
        """The evaluated layers, ascending."""
        return sorted(int(L) for L in self.doc["layers"])
