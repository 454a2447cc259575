"""armstone outside its checkout: build the wheel, install it into a fresh venv in a temporary folder,
and run `armstone init` and the smoke pipeline there (no file of the checkout is read at run time):
every stage's config resolves (`pipeline show`, a dry run of all nine stages) and the first two
stages run for real (slice, robot: the task and robot files come from the starter project). The
whole smoke run is tests/integration/test_smoke_pipeline.py's (12 minutes on a loaded CI machine:
not twice).

The fresh venv gets armstone from the wheel alone (``--no-deps``); its dependencies come from the
project venv's site-packages through a ``.pth`` line, so the test needs no download of numpy,
pybullet or OMPL and stays fast. pip builds the wheel in isolation (setuptools from pip's cache or
the registry). The project venv's ``.pth`` hooks are copied (cmeel's puts pinocchio on the path),
except the editable install's finder, and the test checks that armstone imports from the wheel.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
import sysconfig
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
SOURCES = ["armstone", "pipelines", "configs", "tasks", "pyproject.toml", "setup.py", "MANIFEST.in", "README.md"]


def _run(args: list[str], cwd: Path, env: dict, timeout: float = 900, ok=(0,)) -> subprocess.CompletedProcess[str]:
    r = subprocess.run(args, cwd=cwd, env=env, text=True, capture_output=True, timeout=timeout)
    assert r.returncode in ok, f"{args}\n{r.stdout[-3000:]}\n{r.stderr[-3000:]}"
    return r


@pytest.mark.slow
def test_wheel_in_a_fresh_venv_runs_init_and_the_smoke_pipeline(tmp_path):
    env = {k: v for k, v in os.environ.items() if not k.startswith(("ARMSTONE_", "PYTHON", "VIRTUAL_ENV"))}
    src = tmp_path / "src"
    for name in SOURCES:  # a copy: the build's own build/ and egg-info stay out of the checkout
        (shutil.copytree if (ROOT / name).is_dir() else shutil.copyfile)(
            ROOT / name, src / name, **({"ignore": shutil.ignore_patterns("__pycache__")} if (ROOT / name).is_dir() else {}))
    _run([sys.executable, "-m", "pip", "wheel", "--no-deps", "-q", "-w", str(tmp_path / "dist"), str(src)], tmp_path, env)
    (wheel,) = (tmp_path / "dist").glob("armstone-*.whl")
    venv = tmp_path / "venv"
    _run([sys.executable, "-m", "venv", "--without-pip", str(venv)], tmp_path, env)
    py = venv / "bin" / "python"
    site = Path(_run([str(py), "-c", "import sysconfig; print(sysconfig.get_paths()['purelib'])"], tmp_path, env).stdout.strip())
    deps = Path(sysconfig.get_paths()["purelib"])
    (site / "00-project-deps.pth").write_text(f"{deps}\n")  # read first: the .pth files below import from it
    for pth in deps.glob("*.pth"):  # cmeel's (pinocchio's prefix) and the like; not the editable armstone's
        if not pth.name.startswith("__editable__"):
            shutil.copyfile(pth, site / pth.name)
    _run([str(py), "-m", "pip", "install", "--no-deps", "--no-index", "-q", str(wheel)], tmp_path, env)
    armstone = venv / "bin" / "armstone"
    where = _run([str(py), "-c", "import armstone, os; print(os.path.realpath(armstone.__file__))"], tmp_path, env).stdout
    assert where.startswith(str(site)), where  # the wheel's armstone, not the checkout's
    work = tmp_path / "work"
    work.mkdir()
    _run([str(armstone), "init", "proj"], work, env)
    proj = work / "proj"
    assert (proj / "pipelines" / "smoke.yaml").is_file() and (proj / "configs" / "robot" / "armstone.yaml").is_file()
    # A pipeline copied alone into a folder resolves its configs and tasks from the package.
    alone = work / "alone"
    alone.mkdir()
    shutil.copyfile(proj / "pipelines" / "smoke.yaml", alone / "smoke.yaml")
    shown = _run([str(armstone), "pipeline", "show", "smoke.yaml"], alone, env).stdout
    assert "stages:" in shown and "simulate" in shown
    dry = _run([str(armstone), "pipeline", "run", "smoke", "--dry-run"], proj, env).stdout
    assert sum(ln.strip().startswith("would run") for ln in dry.splitlines()) == 9, dry
    for stage in ("task", "robot"):
        r = _run([str(armstone), "pipeline", "run", "smoke", "--until", stage], proj, env)
        assert f"{stage} done" in r.stdout, r.stdout
    r = _run([str(armstone), "pipeline", "status", "smoke", "--json"], proj, env, ok=(0, 1))
    status = {d["stage"]: d["status"] for d in __import__("json").loads(r.stdout)}
    assert status["task"] == status["robot"] == "cached" and status["simulate"] == "missing"
