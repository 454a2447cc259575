"""Loading the stage registry (what every ``armstone pipeline`` command does before it can tell a
cached stage from one to run) loads the stages' configs and the domain's settings modules, not the
planner, the map build, the MPC or the closed loop: a warm no-op pays for none of them. Nor does it
load the stages its pipeline does not name, or the process pool before a stage needs one."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]

#: Modules a stage needs only when it runs (each with numpy-heavy or OMPL/pybullet-facing code).
RUN_ONLY = [
    "armstone.control.mpc",
    "armstone.control.costs",
    "armstone.plan.tcpp",
    "armstone.plan.smoothing",
    "armstone.plan.transit",
    "armstone.plan.validity",
    "armstone.reach.build",
    "armstone.reach.map",
    "armstone.sim.build",
    "armstone.sim.layer_run",
    "armstone.sim.loop",
    "armstone.sim.plant",
    "armstone.task.print_task",
]


def _armstone_modules_after(code: str) -> set[str]:
    """The ``armstone.*`` modules (and the pool's) a fresh interpreter holds after ``code``."""
    code += (
        "\nimport json, sys\n"
        "print(json.dumps(sorted(m for m in sys.modules if m.startswith(('armstone.', 'multiprocessing', "
        "'concurrent.futures', 'numpy')))))\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True, cwd=ROOT).stdout
    return set(json.loads(out.splitlines()[-1]))


def test_the_registry_loads_settings_not_the_domain_run():
    code = (
        "import json, sys\n"
        "from armstone.stages import registry\n"
        "dict(registry())  # every stage's definition\n"
        "print(json.dumps(sorted(m for m in sys.modules if m.startswith('armstone.'))))\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    loaded = set(json.loads(out))
    assert "armstone.plan.tcpp_settings" in loaded and "armstone.reach.map_settings" in loaded  # it looked
    assert sorted(m for m in RUN_ONLY if m in loaded) == []


def test_the_registry_loads_no_numpy():
    # a warm no-op never imports numpy (armstone.pipeline.artifact counts on it): the settings
    # modules the stage configs are derived from import none
    code = "import sys\nfrom armstone.stages import registry\ndict(registry())\nprint('numpy' in sys.modules)\n"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out.strip() == "False"


def test_the_registry_names_every_stage_and_imports_none():
    loaded = _armstone_modules_after(
        "from armstone.stages import STAGE_MODULES, registry\n"
        "reg = registry()\n"
        "assert list(reg) == list(STAGE_MODULES) and len(reg) == len(STAGE_MODULES)\n"
        "assert 'slice' in reg and 'nope' not in reg and reg.get('nope') is None\n"
    )
    assert sorted(m for m in loaded if m.startswith("armstone.stages.")) == []


def test_a_pipeline_loads_the_stages_it_names_only():
    # slice-slab names one slice stage: none of the simulation's, the map's or the planner's configs load
    loaded = _armstone_modules_after(
        "from pathlib import Path\n"
        "from armstone.pipeline.spec import load_pipeline\n"
        "from armstone.stages import registry\n"
        "p = load_pipeline(Path('pipelines/slice-slab.yaml'), registry())\n"
        "assert [s.kind for s in p.stages.values()] == ['slice']\n"
    )
    stages = sorted(m for m in loaded if m.startswith("armstone.stages."))
    assert stages == ["armstone.stages.slice", "armstone.stages.task_config"]
    assert "armstone.sim.plant_settings" not in loaded and "armstone.control.settings" not in loaded


def test_deciding_the_smoke_pipeline_starts_no_pool_and_loads_no_unnamed_stage(tmp_path):
    # the smoke pipeline names every stage but export; its run, cached or not, decides before it
    # runs anything, and the process pool's modules wait for the first stage that maps work out
    loaded = _armstone_modules_after(
        "from armstone.cli import main\n"
        f"main(['pipeline', 'run', 'smoke', '--dry-run', '--store', {str(tmp_path / 'store')!r}])\n"
    )
    assert "armstone.stages.simulate" in loaded and "armstone.pipeline.runner" in loaded  # it looked
    assert "armstone.stages.export" not in loaded
    assert sorted(m for m in loaded if m.startswith(("multiprocessing", "concurrent.futures", "numpy"))) == []


def _models_under(model: type) -> list[type]:
    """``model`` and every model class its fields hold (in unions, lists, dicts), depth first."""
    import typing

    from pydantic import BaseModel

    seen: list[type] = []

    def visit(tp: object) -> None:
        if isinstance(tp, type) and issubclass(tp, BaseModel):
            if tp in seen:
                return
            seen.append(tp)
            for info in tp.model_fields.values():
                visit(info.annotation)
        for arg in typing.get_args(tp):
            visit(arg)

    visit(model)
    return seen


def test_the_stage_configs_and_their_settings_need_no_annotation_evaluated():
    # a string annotation (``from __future__ import annotations``) costs pydantic or
    # typing.get_type_hints a compile and an eval, about 115 k instructions, each time a class
    # is built: the warm no-op built some 470 of them (armstone.pipeline.settings_model)
    import dataclasses

    from armstone.pipeline.settings_model import derived_from
    from armstone.stages import registry

    strings = []
    for stage in registry().values():
        for model in _models_under(stage.config):
            own = [f"{model.__qualname__}.{k}" for k, v in vars(model).get("__annotations__", {}).items()
                   if isinstance(v, str)]
            settings = derived_from(model)
            if settings is not None:
                own += [f"{settings.__qualname__}.{f.name}" for f in dataclasses.fields(settings) if isinstance(f.type, str)]
            strings += own
    assert strings == []
