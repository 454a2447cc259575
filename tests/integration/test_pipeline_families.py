"""The bowtie's pipelines share what they say they share: the same stage keys, so one store computes
each artifact once and the report compares runs made from the same inputs.

bowtie-compare, table1-seeds and bowtie-paper each say in their header which stages are
bowtie.yaml's; a robot or config file changed in one and not the others would silently make them
compare different robots (it did: bowtie.yaml moved to the legacy mount and the others did not).
"""

from __future__ import annotations

from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]


def _keys(name: str) -> dict[str, str]:
    from armstone.pipeline.runner import pipeline_keys
    from armstone.pipeline.spec import load_pipeline
    from armstone.stages import registry

    return pipeline_keys(load_pipeline(REPO / "pipelines" / f"{name}.yaml", registry(), []))[0]


@pytest.fixture(scope="module")
def bowtie(request: pytest.FixtureRequest) -> dict[str, str]:
    mp = pytest.MonkeyPatch()
    mp.chdir(REPO)
    request.addfinalizer(mp.undo)
    return _keys("bowtie")


@pytest.mark.parametrize("name, shared", [
    ("bowtie-compare", ["task", "robot", "irm", "plan", "smooth", "regions"]),
    ("table1-seeds", ["task", "robot", "irm", "plan", "smooth", "regions"]),
    ("bowtie-paper", ["task", "robot", "irm"]),
])
def test_upstream_stages_are_the_main_jobs(bowtie: dict[str, str], name: str, shared: list[str]) -> None:
    keys = _keys(name)
    assert {s: keys[s] for s in shared} == {s: bowtie[s] for s in shared}


def test_bowtie_compare_hybrid_is_the_main_jobs_simulation(bowtie: dict[str, str]) -> None:
    assert _keys("bowtie-compare")["sim-hybrid"] == bowtie["simulate"]


def test_table1_seeds_seed_zero_is_bowtie_compare(bowtie: dict[str, str]) -> None:
    compare, seeds = _keys("bowtie-compare"), _keys("table1-seeds")
    assert seeds["sim-quadratic-s0"] == compare["sim-quadratic"]
    assert seeds["sim-barrier-s0"] == compare["sim-barrier"]
    # Five seeds a mode, all different simulations.
    sims = [k for s, k in seeds.items() if s.startswith("sim-")]
    assert len(sims) == 15 and len(set(sims)) == 15


def test_bowtie_paper_sets_the_preset_beside_the_main_jobs_chain(bowtie: dict[str, str]) -> None:
    keys = _keys("bowtie-paper")
    for stage in ("plan", "smooth", "regions"):
        assert keys[f"{stage}-default"] == bowtie[stage]
        assert keys[f"{stage}-paper"] != bowtie[stage]
    assert keys["sim-default"] == bowtie["simulate"]
    assert keys["eval-default"] == bowtie["evaluate"]
