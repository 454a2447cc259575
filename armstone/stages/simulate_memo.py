"""The simulate stage's memo: a layer's key (what its closed loop depends on, and nothing else) and
the entry's writing, committing and loading.

A layer's simulation is ``simulate_layer(run, model, ref)`` (:mod:`armstone.sim.layer_run`): the
run's settings, the robot and the layer's own reference. Its key hashes exactly those, as the
stage hands them to the worker: every field of :class:`armstone.sim.layer_run.LayerRunSettings`
(seed, plant, errors, servo, localisation, delays in ticks, MPC, start pose...), generically, so a
setting added there is in the key without anyone listing it; the robot artifact's key; each array
of the layer's :class:`armstone.sim.session.LayerReference` (the task layer, its smoothed base
reference and its regions, by content, so another layer's change leaves it alone); and the
stage's version. Of the faults only the layer's own events count, with their place in the list
(the log and metrics name a fault by it), and the detection and recovery settings only when the
layer has one; a layer with faults also depends on what its re-plan reads (the task, map and robot
artifacts by key, the plan's ``validity.json`` and the regions' parameters). What the stage derives
from the simulation later (the files, the contact metrics against earlier beads, the log's
timeline) is not in the key: it is recomputed from the stored result (``log:``,
``contact_rate_hz`` and ``layers`` change no layer key).
"""

from __future__ import annotations

import dataclasses
import hashlib
from typing import Any

from armstone.pipeline.keys import stage_key

#: Bump when the meaning of a layer key, or the layout of what an entry stores (armstone.sim.trace_exact), changes:
#: every layer key changes with it.
MEMO_SCHEMA = 1


def _digest(a: Any) -> str:
    import numpy as np

    arr = np.ascontiguousarray(a)
    h = hashlib.sha256(f"{arr.dtype.str}{arr.shape}".encode())
    h.update(arr.tobytes())
    return h.hexdigest()


def plain(obj: Any) -> Any:
    """``obj`` as canonical JSON data: dataclasses by class and field, arrays by content digest.

    Raises
    ------
    TypeError
        For a value of any other type (a key must not silently leave something out).
    """
    import numpy as np

    if dataclasses.is_dataclass(obj) and not isinstance(obj, type):
        return {"__class__": type(obj).__qualname__,
                **{f.name: plain(getattr(obj, f.name)) for f in dataclasses.fields(obj)}}
    if isinstance(obj, np.ndarray):
        return {"__array__": _digest(obj)}
    if isinstance(obj, np.generic):
        return obj.item()
    if isinstance(obj, dict):
        return {str(k): plain(v) for k, v in obj.items()}
    if isinstance(obj, list | tuple):
        return [plain(v) for v in obj]
    if obj is None or isinstance(obj, bool | int | float | str):
        return obj
    raise TypeError(f"a layer key cannot hold a {type(obj).__name__}: {obj!r}")


def layer_key_material(version: str, run: Any, ref: Any, input_keys: dict[str, str | None]) -> dict[str, Any]:
    """What the key of layer ``ref.layer``'s simulation is made of (see the module's doc).

    ``run`` is the :class:`~armstone.sim.layer_run.LayerRunSettings` every layer gets, ``ref`` the
    layer's reference, ``input_keys`` the stage's input artifact keys (``task``, ``robot``, ``irm``).
    """
    own = [] if run.faults is None else [(i, e) for i, e in enumerate(run.faults.events) if e.layer == ref.layer]
    faults = replan = None
    if own:
        faults = {"events": [{"index": i, "event": plain(e)} for i, e in own],
                  "detection": plain(run.faults.detection), "recovery": plain(run.faults.recovery)}
        if run.replan is not None:
            src = run.replan
            replan = {"task": input_keys.get("task"), "irm": input_keys.get("irm"), "robot": input_keys.get("robot"),
                      "spec": plain(src.spec), "regions": plain(src.regions), "seed": src.seed}
    return {
        "schema": MEMO_SCHEMA,
        "stage": "simulate",
        "version": version,
        "loop": plain(dataclasses.replace(run, faults=None, replan=None)),
        "faults": faults,
        "replan": replan,
        "robot": input_keys.get("robot"),
        "reference": plain(ref),
    }


def layer_key(version: str, run: Any, ref: Any, input_keys: dict[str, str | None]) -> str:
    """The content key of layer ``ref.layer``'s simulation (sha256 hex of :func:`layer_key_material`)."""
    return stage_key(layer_key_material(version, run, ref, input_keys))


def memo_load(entry):
    """``(trace, diverged)`` of a layer from its memo entry, as the simulation returned them."""
    from armstone.sim.trace_exact import load_result

    return load_result(entry.dir)  # its files were re-hashed when the memo handed it out


def memo_store(entry, trace, diverged, log) -> float:
    """Write a layer's simulation into its memo entry and commit it; the wall time it took, s.

    The memo only saves later runs time: an entry that cannot be written (its staging folder gone,
    the disk full) is warned about and left uncommitted (the run drops it), and the layer's own files,
    written apart, stand."""
    from armstone.sim.trace_exact import save_result

    return _write(entry, lambda d: save_result(d, trace, diverged), log)


def memo_commit(entry, files: dict[str, bytes], log) -> float:
    """Write a layer's memo copy made on a worker (``armstone.stages.simulate._layer_files``: name -> bytes) into its memo
    entry and commit it, as :func:`memo_store` does; the wall time it took, s."""

    def write(directory) -> None:
        directory.mkdir(parents=True, exist_ok=True)
        for name, data in files.items():
            (directory / name).write_bytes(data)

    return _write(entry, write, log)


def _write(entry, write, log) -> float:
    """``write(entry.dir)`` and commit the entry (see :func:`memo_store`); the wall time it took, s."""
    import time

    t0 = time.perf_counter()
    try:
        write(entry.dir)
        entry.commit()
    except OSError as exc:
        log.warning("%s: its memo entry could not be stored (%s); later runs will simulate it again",
                    entry.label, exc)
    return time.perf_counter() - t0
