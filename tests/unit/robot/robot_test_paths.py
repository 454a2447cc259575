"""Paths the robot tests share (a uniquely named module: test folders have no __init__.py)."""

from pathlib import Path

ROOT = Path(__file__).resolve().parents[3]
COMMITTED = ROOT / "tests" / "data" / "armstone_robot" / "robot.json"
CONFIG = ROOT / "configs" / "robot" / "armstone-legacy.yaml"
