"""Every numeric key of every real stage refuses infinity and NaN with a located message, whatever
model it belongs to (stage configs and the plain pydantic models nested in them)."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import pytest

from armstone.pipeline.errors import ConfigError
from armstone.pipeline.spec import load_pipeline
from armstone.stages import registry

ROOT = Path(__file__).resolve().parents[3]
SMOKE = ROOT / "pipelines" / "smoke.yaml"


def _numeric_leaves(obj: Any, path: tuple[str, ...] = ()) -> list[tuple[tuple[str, ...], bool]]:
    """(key path, is an integer) of every number in a resolved config."""
    if isinstance(obj, bool):
        return []
    if isinstance(obj, int | float):
        return [(path, isinstance(obj, int))]
    if isinstance(obj, dict):
        return [leaf for k, v in obj.items() for leaf in _numeric_leaves(v, (*path, str(k)))]
    if isinstance(obj, list):
        return [leaf for i, v in enumerate(obj) for leaf in _numeric_leaves(v, (*path, str(i)))]
    return []


def _overrides(config: dict[str, Any], name: str, value: str) -> tuple[list[str], dict[str, tuple[int, bool]]]:
    """``--set`` texts that make every number of a stage's config ``value`` (a list of numbers is
    set whole), and, per key, the override's line and whether the key is an integer."""
    texts: list[str] = []
    expect: dict[str, tuple[int, bool]] = {}
    lists: dict[tuple[str, ...], int] = {}
    for path, is_int in _numeric_leaves(config):
        parent = config
        for comp in path[:-1]:
            parent = parent[int(comp)] if isinstance(parent, list) else parent[comp]
        if isinstance(parent, list) and all(isinstance(x, int | float) for x in parent):
            if path[:-1] not in lists:
                texts.append(f"{'.'.join((name, *path[:-1]))}=[{', '.join([value] * len(parent))}]")
                lists[path[:-1]] = len(texts)
            line = lists[path[:-1]]
        else:
            texts.append(f"{'.'.join((name, *path))}={value}")
            line = len(texts)
        expect[".".join((name, *path))] = (line, is_int)
    return texts, expect


STAGES = load_pipeline(SMOKE, registry()).stages


def test_the_smoke_pipeline_has_many_numeric_keys() -> None:
    n = sum(len(_numeric_leaves(st.config_json)) for st in STAGES.values())
    assert n > 100 and any(_numeric_leaves(STAGES["simulate"].config_json))


@pytest.mark.parametrize("value", [".inf", "-.inf", ".nan", "1e400"])
@pytest.mark.parametrize("stage", sorted(STAGES))
def test_every_numeric_key_refuses_a_non_finite_value(stage: str, value: str) -> None:
    texts, expect = _overrides(STAGES[stage].config_json, stage, value)
    if not texts:
        pytest.skip(f"stage {stage} has no numbers")
    with pytest.raises(ConfigError) as info:
        load_pipeline(SMOKE, registry(), texts)
    problems = info.value.problems
    missed = []
    for key, (line, is_int) in expect.items():
        hits = [p for p in problems if p.key == key and p.file == "--set" and p.line == line]
        # '1e400' for an integer key is not an integer at all, which is said as such
        said = ("finite", "valid integer") if is_int and value == "1e400" else ("finite",)
        if not any(any(w in p.message for w in said) for p in hits):
            missed.append(f"{key}: {[p.located() for p in problems if p.key == key] or 'accepted'}")
    assert not missed, "\n".join(missed)
