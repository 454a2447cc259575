"""Regenerate tests/data/armstone_robot/ (the assembled Armstone model other areas test against).

    .venv/bin/python scripts/make_test_robot.py

Reads configs/robot/armstone-legacy.yaml and writes robot.urdf, meshes/, collisions.json and robot.json
with the same code the ``robot`` stage runs (armstone.robot.assemble_robot).
"""

from __future__ import annotations

import shutil
import sys
from pathlib import Path

import yaml

ROOT = Path(__file__).resolve().parents[1]


def main() -> int:
    from armstone.robot.assemble import assemble_robot

    cfg_path = ROOT / "configs" / "robot" / "armstone-legacy.yaml"
    out = ROOT / "tests" / "data" / "armstone_robot"
    if out.exists():
        shutil.rmtree(out)
    out.mkdir(parents=True)
    model = assemble_robot(yaml.safe_load(cfg_path.read_text()), out, config_dir=cfg_path.parent)
    print(f"wrote {out}: {model.n_joints} joints, {len(model.collision_pairs)} collision pairs")
    return 0


if __name__ == "__main__":
    sys.exit(main())
