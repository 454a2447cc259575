"""A layer's simulation result written without loss, so it can stand in for simulating the layer again.

``trace.npz`` (:meth:`armstone.sim.trace.SimTrace.save`) rounds poses to float32, while the
simulate stage's metrics and files come from the float64 trace the loop made. :func:`save_result`
keeps every field at its own dtype (and whether and where the layer diverged), and
:func:`load_result` gives back a trace equal to it, field for field and bit for bit: what the
stage derives from it (files, metrics) is then the same as from the simulation itself. Wall-clock
fields go to their own timings file, as in ``trace.npz``. ``meta`` keeps its keys' order (the
MCAP log's metadata prints a fault's record as it is ordered).
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from armstone.io.artifact_files import open_npz, save_npz_deflate
from armstone.sim.trace import _ARRAYS, TIMING_META, WALL_CLOCK, SimTrace

FORMAT = "armstone.sim.trace-exact/1"
#: File names inside the unit the result is written to.
RESULT_FILE = "result.npz"
TIMINGS_FILE = "timings.npz"


def save_result(directory: Path, trace: SimTrace, diverged: tuple[float, str] | None) -> None:
    """Write the trace losslessly (deflated) and the divergence (None: it did not) into ``directory``."""
    directory = Path(directory)
    directory.mkdir(parents=True, exist_ok=True)
    arrays = {name: np.asarray(getattr(trace, name)) for name in _ARRAYS if name not in WALL_CLOCK}
    meta = {k: v for k, v in trace.meta.items() if k not in TIMING_META}
    arrays.update(layer=np.asarray(trace.layer, dtype=np.int64), barrier_names=np.asarray(json.dumps(trace.barrier_names)),
                  meta=np.asarray(json.dumps(meta)), format=np.asarray(FORMAT),
                  diverged=np.asarray(json.dumps(None if diverged is None else [float(diverged[0]), str(diverged[1])])))
    # Deflate level 1, not savez_compressed's 6: a bowtie layer's result is 47.8 MB in 1.8 s of CPU
    # against 3.6 s (measured at stop 25), written in the stage's process while the workers simulate.
    with (directory / RESULT_FILE).open("wb") as f:
        save_npz_deflate(f, arrays, level=1)
    with (directory / TIMINGS_FILE).open("wb") as f:
        np.savez(f, **trace.timing_arrays())


def load_result(directory: Path) -> tuple[SimTrace, tuple[float, str] | None]:
    """``(trace, diverged)`` as :func:`save_result` was given them (the wall-clock fields included).

    Raises
    ------
    ValueError
        If the file is of another format.
    """
    directory = Path(directory)
    with open_npz(directory / RESULT_FILE, "a simulated layer's result") as data:
        if str(data["format"]) != FORMAT:
            raise ValueError(f"{directory / RESULT_FILE}: expected format {FORMAT!r}, got {str(data['format'])!r}")
        kwargs = {name: data[name] for name in _ARRAYS if name not in WALL_CLOCK}
        kwargs.update(layer=int(data["layer"]), barrier_names=json.loads(str(data["barrier_names"])),
                      meta=json.loads(str(data["meta"])))
        div = json.loads(str(data["diverged"]))
    with open_npz(directory / TIMINGS_FILE, "a simulated layer's timings") as tim:
        for name in WALL_CLOCK:
            kwargs[name] = tim[name]
        for key in TIMING_META:
            if key in tim.files and np.isfinite(tim[key]):
                kwargs["meta"][key] = float(tim[key])
    return SimTrace(**kwargs), (None if div is None else (float(div[0]), str(div[1])))
