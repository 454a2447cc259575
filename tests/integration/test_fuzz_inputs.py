"""Seeded fuzzing of what users hand the slice stage: mutated G-code files and task YAMLs.

Each mutant is written to a real file and goes the way the stage takes it: G-code through
``read_gcode`` and ``gcode_task`` with the world's bounds, task YAMLs through the engine's loader
(``FILE:LINE`` validation) and then the stage's ``build_task`` and ``check_task``. The only
outcomes allowed are a task or a located refusal (:class:`InputError`, :class:`ConfigError`);
anything else is a bug, and so is a case that runs longer than its watchdog (a hang).
"""

from __future__ import annotations

import math
import shutil
import signal
import time
from collections import Counter
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import yaml

from armstone.errors import InputError
from armstone.pipeline.errors import ConfigError

ROOT = Path(__file__).resolve().parents[2]
EXAMPLES = ROOT / "tasks" / "examples"
#: Seconds one case may take before it counts as a hang (chosen here: the slowest clean case
#: takes about 0.5 s on this 2-core machine under load; 20 s is a hang, not noise).
WATCHDOG_S = 20


class Hang(Exception):
    pass


@contextmanager
def watchdog(seconds: int) -> Iterator[None]:
    def fire(signum: int, frame: Any) -> None:
        raise Hang(f"no answer after {seconds} s")

    old = signal.signal(signal.SIGALRM, fire)
    signal.alarm(seconds)
    try:
        yield
    finally:
        signal.alarm(0)
        signal.signal(signal.SIGALRM, old)


def run_case(fn: Callable[[], Any]) -> str:
    """``"ok"`` or the name of the located refusal; anything else propagates."""
    with watchdog(WATCHDOG_S):
        try:
            fn()
            return "ok"
        except (InputError, ConfigError) as exc:
            return type(exc).__name__


# ------------------------------------------------------------------ G-code mutants
WEIRD_LINES = [
    "G2 X0 Y0 I0 J0 E1", "G3 X10 Y0 R0 E1", "G2 X1e3 Y0 I1e4 J0 E1", "G91", "G90", "G20", "G21", "G28", "G28 Z",
    "G92 X1e4", "G92 E0", "G1 Z-1", "G1 E-1e9", "G1 X1e400 E1", "G1 Xnan E1", "G1 X-", "G1 X1..2", "M84",
    "M104 S0", ";LAYER_COUNT:99", ";LAYER:", ";LAYER_CHANGE", ";Z:abc", ";Z:1e400", ";HEIGHT:-1", "T0", "N5", "*",
    "(", "G1 X1e5 Y1e5 E1", "G1 X5 Y5 E1e-30", "G1 F0", "G0", "G4 P1e9", "M82", "M83", "G1 X1.5e2 Y-2.0e2 E3",
    "G1X10Y5E3", "%", "EXCLUDE_OBJECT_START NAME=a", "\t", "G1 X0 Y0 Z0.2 E-5", "G2 X0 Y0 R-5 E1",
]
NUMBERS = ["0", "-0", "1e400", "-1e400", "1e9", "-1e9", "1e-9", "5e", ".", "-", "nan", "inf", "999999", "-2.0e2", ""]


def _cura_sample() -> str:
    from armstone.task.gcode_write import gcode_text
    from armstone.task.layer import Layer
    from armstone.task.print_task import PrintTask

    rng = np.random.default_rng(11)
    layers = []
    for k in range(3):
        n = 30
        xy = np.cumsum(rng.uniform(-0.03, 0.03, (n, 2)), axis=0)
        xyz = np.column_stack([xy, np.full(n, 0.006 * (k + 1) + 0.01)])
        s = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(xyz, axis=0), axis=1))])
        ext = rng.random(n) > 0.2
        layers.append(Layer(k, xyz, np.tile([0, 1, 0, 0.0], (n, 1)), s, s / 0.03, ext, 0.006 * (k + 1), 0.006,
                            np.zeros(n, np.int16)))
    task = PrintTask("fuzz", layers, 0.006, 0.006, 0.03, 0.0025, 0.01, ["WALL-OUTER"])
    return gcode_text(task, "cura")


def mutate_gcode(text: str, rng: np.random.Generator) -> str | bytes:
    lines = text.split("\n")
    for _ in range(int(rng.integers(1, 4))):
        op = int(rng.integers(0, 8))
        i = int(rng.integers(0, len(lines)))
        if op == 0:  # cut at a byte
            return "\n".join(lines)[: int(rng.integers(0, len(text)))]
        if op == 1 and len(lines) > 1:
            del lines[i]
        elif op == 2:
            lines.insert(i, lines[int(rng.integers(0, len(lines)))])
        elif op == 3:
            lines.insert(i, WEIRD_LINES[int(rng.integers(0, len(WEIRD_LINES)))])
        elif op == 4:  # a number replaced
            words = lines[i].split(" ")
            j = int(rng.integers(0, len(words)))
            if words[j][:1].isalpha():
                words[j] = words[j][0] + NUMBERS[int(rng.integers(0, len(NUMBERS)))]
            lines[i] = " ".join(words)
        elif op == 5 and lines[i]:  # a character flipped
            k = int(rng.integers(0, len(lines[i])))
            lines[i] = lines[i][:k] + chr(int(rng.integers(32, 127))) + lines[i][k + 1 :]
        elif op == 6:  # lines swapped
            j = int(rng.integers(0, len(lines)))
            lines[i], lines[j] = lines[j], lines[i]
        elif op == 7 and rng.random() < 0.2:  # binary junk
            return ("\n".join(lines)).encode()[: int(rng.integers(0, len(text)))] + bytes(rng.integers(0, 256, 16, dtype=np.uint8))
    return "\n".join(lines)


@pytest.mark.timeout(300)
def test_fuzzed_gcode_is_read_or_refused_with_a_location(tmp_path: Path) -> None:
    from armstone.stages.slice import SliceConfig, build_task, check_task

    bases = [(EXAMPLES / "rounded_wall.prusaslicer.gcode").read_text(), _cura_sample()]
    rng = np.random.default_rng(20261217)
    outcomes: Counter = Counter()
    slowest = 0.0
    for case in range(300):
        data = mutate_gcode(bases[case % len(bases)], rng)
        path = tmp_path / f"case{case}.gcode"
        path.write_bytes(data if isinstance(data, bytes) else data.encode())

        def run() -> None:  # as the stage does: the task, then the world bounds
            cfg = SliceConfig.model_validate({"name": "fuzz", "source": {"kind": "gcode", "file": str(path)}})
            check_task(build_task(cfg), cfg, str(path))

        t0 = time.perf_counter()
        try:
            outcomes[run_case(run)] += 1
        except Exception as exc:
            raise AssertionError(f"case {case} ({path}) raised {type(exc).__name__}: {exc}") from exc
        slowest = max(slowest, time.perf_counter() - t0)
    # both kinds of outcome are exercised: mutants that still print, and refusals
    assert outcomes["ok"] >= 30 and outcomes["InputError"] >= 30, outcomes


# ------------------------------------------------------------------ task YAML mutants
JUNK: list[Any] = [None, 0, -1, 1e-9, 1e9, "1e400", "3 s", "10 km", "abc", True, [], {}, [1, 2], "-5 mm", "nan",
                   float("nan"), float("inf"), "1 deg", 10**30]


def _paths(tree: Any, prefix: tuple = ()) -> Iterator[tuple]:
    if isinstance(tree, dict):
        for k, v in tree.items():
            yield (*prefix, k)
            yield from _paths(v, (*prefix, k))
    elif isinstance(tree, list):
        for i, v in enumerate(tree):
            yield (*prefix, i)
            yield from _paths(v, (*prefix, i))


def _set(tree: Any, path: tuple, value: Any, delete: bool = False) -> None:
    for k in path[:-1]:
        tree = tree[k]
    if delete:
        del tree[path[-1]]
    else:
        tree[path[-1]] = value


def mutate_task(base: dict, rng: np.random.Generator) -> str:
    import copy

    tree = copy.deepcopy(base)
    for _ in range(int(rng.integers(1, 3))):
        paths = list(_paths(tree))
        if not paths:
            break
        path = paths[int(rng.integers(0, len(paths)))]
        op = int(rng.integers(0, 5))
        value = tree
        for k in path:
            value = value[k]
        if op == 4 and isinstance(value, int | float) and not isinstance(value, bool):  # a plausible number off
            factor = float(rng.choice([0.01, 0.3, 3.0, -1.0]))
            _set(tree, path, type(value)(value * factor) if isinstance(value, float) else max(1, round(value * factor)))
        elif op == 0:
            _set(tree, path, None, delete=True)
        elif op == 1:
            _set(tree, path, JUNK[int(rng.integers(0, len(JUNK)))])
        elif op == 2:
            _set(tree, (*path[:-1], "unknown_key"), 1) if isinstance(path[-1], str) else None
        else:  # a kind swapped
            kinds = ["parametric", "mesh", "gcode", "polyline", "arc", "sine", "bowtie", "compose", "cross_hatch",
                     "zig_zag", "contour", "area_fill", "spiral"]
            _set(tree, (*path[:-1], "kind"), kinds[int(rng.integers(0, len(kinds)))]) if isinstance(path[-1], str) else None
    text = yaml.safe_dump(tree, sort_keys=False)
    if rng.random() < 0.15:  # a text-level cut or flip: YAML syntax errors
        k = int(rng.integers(0, len(text)))
        text = text[:k] if rng.random() < 0.5 else text[:k] + rng.choice(list(":{}[]-#&*!|>'\"%@`\t")) + text[k + 1 :]
    return text


def _small_tasks() -> list[dict]:
    """Small, quick tasks of every source kind (file paths relative to the fuzz folder)."""
    racetrack = yaml.safe_load((EXAMPLES / "racetrack.yaml").read_text())
    racetrack["source"]["layers"] = 1
    tile = {"name": "tile", "source": {"kind": "parametric", "layers": 1,
                                        "outline": {"kind": "polyline", "closed": True,
                                                    "points_m": [[0, 0], [0.2, 0], [0.2, 0.15], [0, 0.15]]},
                                        "pattern": {"kind": "area_fill", "pitch_m": "1 cm"}}}
    ring = yaml.safe_load((EXAMPLES / "ring.yaml").read_text())
    ring["source"]["max_layers"] = 1
    chamfered = {"name": "chamfered", "source": {"kind": "mesh", "file": "tile_chamfered.stl", "unit": "mm",
                                                  "max_layers": 1, "pattern": {"kind": "contour", "width_m": "2 cm"}}}
    wall = yaml.safe_load((EXAMPLES / "rounded_wall.yaml").read_text())
    wall["source"]["max_layers"] = 1
    return [racetrack, tile, ring, chamfered, wall]


@pytest.mark.timeout(300)
def test_fuzzed_task_yaml_is_built_or_refused_with_a_location(tmp_path: Path) -> None:
    from armstone.pipeline.spec import load_pipeline
    from armstone.stages import registry
    from armstone.stages.slice import build_task, check_task

    for f in ("ring.stl", "rounded_wall.prusaslicer.gcode"):
        shutil.copy(EXAMPLES / f, tmp_path / f)
    shutil.copy(ROOT / "tests" / "data" / "meshes" / "tile_chamfered.stl", tmp_path / "tile_chamfered.stl")
    reg = registry()
    bases = _small_tasks()
    rng = np.random.default_rng(17)
    outcomes: Counter = Counter()
    for case in range(200):
        task_file = tmp_path / f"task{case}.yaml"
        task_file.write_text(mutate_task(bases[case % len(bases)], rng))
        pipe = tmp_path / f"pipe{case}.yaml"
        pipe.write_text(yaml.safe_dump({"name": f"fuzz{case}", "stages": {"task": {"uses": "slice",
                                                                                    "config": task_file.name}}}))

        def run() -> None:
            p = load_pipeline(pipe, reg)
            cfg = p.stages["task"].config
            task = build_task(cfg)
            check_task(task, cfg, getattr(cfg.source, "file", None))
            assert task.n_layers >= 1 and all(math.isfinite(v) for layer in task.layers for v in layer.xyz_m.ravel()[:3])

        try:
            outcomes[run_case(run)] += 1
        except Exception as exc:
            raise AssertionError(f"case {case} ({task_file}) raised {type(exc).__name__}: {exc}\n"
                                 f"{task_file.read_text()}") from exc
    assert outcomes["ok"] >= 20 and outcomes["ConfigError"] >= 50, outcomes
