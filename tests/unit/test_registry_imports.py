"""Loading the stage registry (what every ``armstone pipeline`` command does before it can tell a
cached stage from one to run) loads the stages' configs and the domain's settings modules, not the
planner, the map build, the MPC or the closed loop: a warm no-op pays for none of them."""

from __future__ import annotations

import json
import subprocess
import sys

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


def test_the_registry_loads_settings_not_the_domain_run():
    code = (
        "import json, sys\n"
        "from armstone.stages import registry\n"
        "registry()\n"
        "print(json.dumps(sorted(m for m in sys.modules if m.startswith('armstone.'))))\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    loaded = set(json.loads(out))
    assert "armstone.plan.tcpp_settings" in loaded and "armstone.reach.map_settings" in loaded  # it looked
    assert sorted(m for m in RUN_ONLY if m in loaded) == []


def test_the_registry_loads_no_numpy():
    # a warm no-op never imports numpy (armstone.pipeline.artifact counts on it): the settings
    # modules the stage configs are derived from import none
    code = "import sys\nfrom armstone.stages import registry\nregistry()\nprint('numpy' in sys.modules)\n"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out.strip() == "False"
