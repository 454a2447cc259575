"""``armstone.pipeline.yamlout.safe_dump`` is ``yaml.safe_dump``'s text: through libyaml's emitter
only where the two emitters agree, through PyYAML's own everywhere else."""

from __future__ import annotations

import math
import random
import string
from pathlib import Path

import pytest
import yaml

from armstone.pipeline.runner import pipeline_keys
from armstone.pipeline.spec import dump_resolved, load_pipeline
from armstone.pipeline.yamlout import emitted_alike, safe_dump
from armstone.stages import registry

ROOT = Path(__file__).resolve().parents[3]
PIPELINES = sorted((ROOT / "pipelines").glob("*.yaml"))


def _pure(data: object) -> str:
    return yaml.safe_dump(data, sort_keys=False)


@pytest.mark.parametrize("path", PIPELINES, ids=lambda p: p.stem)
def test_every_resolved_pipeline_is_the_pure_emitters_text(path: Path) -> None:
    p = load_pipeline(path, registry())
    keys, _ = pipeline_keys(p)
    text = dump_resolved(p, keys)
    data = yaml.safe_load(text)
    assert emitted_alike(data)  # libyaml wrote it
    assert text == _pure(data)


def _alike_string(rng: random.Random) -> str:
    chars = rng.choice([string.ascii_letters + string.digits + string.punctuation, "abc./_-:", "ab0-:#'\"!&*?|>%@`{}[],=~",
                        "0123456789.e+-_", "yesnoYESNOtrufalsTRUFALS~nul"])
    return "".join(rng.choice(chars) for _ in range(rng.choice([1, 2, 3, 5, 12, 40, 79, 80, 81, 99, 100])))


def _leaf(rng: random.Random) -> object:
    r = rng.random()
    if r < 0.5:
        return _alike_string(rng)
    if r < 0.7:
        return rng.choice([0.0, -0.0, 1e-20, 1e300, math.inf, -math.inf, math.nan, 1 / 3, 2.5e-7, 1e16, rng.uniform(-1e6, 1e6)])
    if r < 0.85:
        return rng.randint(-10**20, 10**20)
    return rng.choice([True, False, None])


def _tree(rng: random.Random, depth: int = 0) -> object:
    r = rng.random()
    if depth > 4 or r < 0.4:
        return _leaf(rng)
    if r < 0.7:
        return [_tree(rng, depth + 1) for _ in range(rng.randint(0, 5))]
    return {(_alike_string(rng) if rng.random() < 0.6 else _leaf(rng)): _tree(rng, depth + 1) for _ in range(rng.randint(0, 5))}


def test_both_emitters_agree_on_data_it_sends_to_libyaml() -> None:
    rng = random.Random(0)
    for _ in range(400):
        data = {"name": _alike_string(rng), "stages": {_alike_string(rng): {"config": _tree(rng)}}}
        assert emitted_alike(data)
        assert yaml.dump(data, Dumper=yaml.CSafeDumper, sort_keys=False) == _pure(data)


@pytest.mark.parametrize("data", [
    {"file": "/home/a user/pipelines/x.yaml"},  # a space: where a long one wraps differs
    {"": {"config": 1}},  # an empty key: libyaml writes it as a simple key, PyYAML as '? ...'
    {"k" * 130: 1},  # a key of 128 characters or more
    {"file": "/tmp/caf\u00e9/" + "x" * 90},  # escapes
    {"layers": (0, 1)},  # not plain YAML data
])
def test_other_data_goes_through_the_pure_emitter(data: dict) -> None:
    assert not emitted_alike(data)
    assert safe_dump(data) == _pure(data)


def test_the_emitters_do_differ_outside_that_data() -> None:
    # why the guard exists: libyaml's text for these is not PyYAML's
    for data in ({"": {"config": 1}}, {"k" * 128: 1}):
        assert yaml.dump(data, Dumper=yaml.CSafeDumper, sort_keys=False) != _pure(data)
