"""Requirements on a stage's results: parsed where written, judged after the run."""

from __future__ import annotations

import pytest

from armstone.errors import InputError
from armstone.pipeline.requirements import Requirement, broken_requirements
from armstone.pipeline.yamlsrc import Loc

LOC = Loc("pipelines/p.yaml", 12)


def test_a_requirement_holds_or_names_each_metric_that_breaks_it():
    r = Requirement.parse("simulate", "layer*.diverged == 0", LOC)
    assert r.broken({"layer0.diverged": 0.0, "layer1.diverged": 0.0, "layer0.ee_mean_mm": 3.0}) == []
    assert r.broken({"layer0.diverged": 0.0, "layer1.diverged": 1.0}) == [
        "simulate.layer1.diverged = 1, required == 0"]
    assert r.located("x") == "pipelines/p.yaml:12: simulate.require: x"
    for text, metrics, ok in [("ee_mean_mm < 3", {"ee_mean_mm": 2.9}, True), ("ee_mean_mm<3", {"ee_mean_mm": 3.0}, False),
                              ("a >= -1.5", {"a": -1.5}, True), ("a != 2", {"a": 2.0}, False),
                              ("a > 1e-3", {"a": 0.01}, True), ("a <= 0", {"a": float("nan")}, False)]:
        assert (Requirement.parse("s", text, LOC).broken(metrics) == []) is ok, text


def test_a_glob_that_matches_nothing_is_broken():
    r = Requirement.parse("simulate", "layer*.divergd == 0", LOC)
    assert r.broken({"layer0.diverged": 0.0}) == ["no metric of simulate matches 'layer*.divergd'"]


@pytest.mark.parametrize("text", ["layer0.diverged", "== 0", "a == zero", "a =< 1", "a == inf", "a == nan"])
def test_malformed_requirements_are_refused_where_written(text):
    with pytest.raises(InputError) as info:
        Requirement.parse("simulate", text, LOC)
    assert info.value.located().startswith("pipelines/p.yaml:12: simulate.require: ")


def test_only_stages_of_this_run_are_judged():
    reqs = {"a": [Requirement.parse("a", "x == 1", LOC)], "b": [Requirement.parse("b", "y == 1", LOC)]}
    assert broken_requirements(reqs, {"a": {"x": 2.0}}) == ["pipelines/p.yaml:12: a.require: a.x = 2, required == 1"]
