"""The README's mesh and G-code examples, run as printed: each task YAML shown is the file on disk,
and each command shown runs (from the repository root, the store and run folders moved to a
temporary directory) and slices every layer."""

from __future__ import annotations

import json
import os
import re
import shlex
import subprocess
import sys
from pathlib import Path

import pytest
import yaml

ROOT = Path(__file__).resolve().parents[2]
README = (ROOT / "README.md").read_text()


def _examples() -> list[tuple[str, str, str]]:
    """(task file, YAML block, command) for every "`tasks/examples/X.yaml` ..." followed by a yaml
    block and a sh block in the README."""
    pat = re.compile(r"`(tasks/examples/[\w.-]+\.yaml)`[^`]*?```yaml\n(.*?)```\s*```sh\n(.*?)```", re.DOTALL)
    return [(m.group(1), m.group(2), m.group(3).strip()) for m in pat.finditer(README)]


EXAMPLES = _examples()


def test_the_readme_shows_a_mesh_and_a_gcode_example() -> None:
    kinds = {yaml.safe_load(block)["source"]["kind"] for _, block, _ in EXAMPLES}
    assert kinds == {"mesh", "gcode"}
    assert "path:" not in README.split("## Adding a task")[1].split("## Layout")[0]  # the key is file:


@pytest.mark.slow
@pytest.mark.parametrize("task_file,block,command", EXAMPLES, ids=[e[0] for e in EXAMPLES])
def test_readme_example_runs_as_printed(tmp_path: Path, task_file: str, block: str, command: str) -> None:
    assert (ROOT / task_file).read_text() == block  # the YAML shown is the file the command slices
    argv = shlex.split(command)
    assert argv[0] == ".venv/bin/armstone" and len(command.splitlines()) == 1
    exe = [str(ROOT / argv[0])] if (ROOT / argv[0]).exists() else [sys.executable, "-m", "armstone"]
    env = {k: v for k, v in os.environ.items() if not k.startswith("ARMSTONE_")}
    env.update(ARMSTONE_STORE=str(tmp_path / "store"), ARMSTONE_RUNS=str(tmp_path / "runs"))
    r = subprocess.run(exe + argv[1:], cwd=ROOT, env=env, text=True, capture_output=True, timeout=600)
    assert r.returncode == 0, r.stdout[-3000:] + r.stderr[-3000:]
    assert "Traceback" not in r.stderr
    (metrics_file,) = (tmp_path / "runs").glob("*/*/metrics.json")
    m = json.loads(metrics_file.read_text())["task"]
    cfg = yaml.safe_load(block)
    if cfg["source"]["kind"] == "mesh":
        import trimesh

        mesh = trimesh.load(ROOT / Path(task_file).parent / cfg["source"]["file"])
        height_m = float(mesh.bounds[1][2] - mesh.bounds[0][2]) * 1e-3
        assert m["layers"] == round(height_m / 0.006) == 6  # every layer
        assert 0 < m["contour.displacement_max_m"] <= m["contour.tolerance_m"] == 0.0015
        assert m["fill.raster_lines"] > 1000
        for k in range(6):
            assert m[f"layer{k}.extruded_length_m"] > 0.99 * m[f"layer{k}.length_m"]
    else:
        assert m["layers"] == 2 and m["gcode.arcs"] == 16
        assert m["gcode.first_travel_dropped_m"] > 0.3  # from the purge line's end to the wall
        assert m["gcode.warnings"] == 0
