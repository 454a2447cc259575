"""Every validation error names its file and line, exits 2, and writes nothing."""

from __future__ import annotations

from pathlib import Path

import pytest
from helpers import make_project

CASES = {
    "yaml_syntax": ("stages:\n  source:\n    uses: demo_source\n    config: {n: 3\n", "pipelines/demo.yaml:5: YAML syntax"),
    "unknown_stage": ("stages:\n  s:\n    uses: demo_sorce\n",
                      "pipelines/demo.yaml:3: s.uses: unknown stage 'demo_sorce'; did you mean 'demo_source'?"),
    "misspelt_key": ("stages:\n  s:\n    uses: demo_source\n    config:\n      seeed: 3\n",
                     "pipelines/demo.yaml:5: s.seeed: unknown key 'seeed'; did you mean 'seed'?"),
    "wrong_type": ("stages:\n  s:\n    uses: demo_source\n    config:\n      n: lots\n",
                   "pipelines/demo.yaml:5: s.n: Input should be a valid integer"),
    "wrong_unit": ("stages:\n  s:\n    uses: demo_source\n    config:\n      offset_m: 2 s\n",
                   "pipelines/demo.yaml:5: s.offset_m: unit 's' is not a unit of m"),
    "missing_input": ("stages:\n  s:\n    uses: demo_source\n  t:\n    uses: demo_sum\n",
                      "pipelines/demo.yaml:4: t.inputs: missing input 'source'"),
    "unknown_input_stage": ("stages:\n  s:\n    uses: demo_source\n  t:\n    uses: demo_sum\n    inputs: {source: src}\n",
                            "pipelines/demo.yaml:6: t.inputs.source: no stage named 'src' in this pipeline"),
    "cycle": ("stages:\n  a:\n    uses: demo_echo\n    inputs: {any: [b]}\n  b:\n    uses: demo_echo\n    inputs: {any: [a]}\n",
              "pipelines/demo.yaml:4: a.inputs: inputs form a cycle among stages a, b"),
    "misspelt_stage_key": ("stages:\n  s:\n    uses: demo_source\n    confg: {n: 3}\n",
                           "pipelines/demo.yaml:4: stages.s.confg: unknown key 'confg'; did you mean 'config'?"),
    "misspelt_inputs": ("stages:\n  s:\n    uses: demo_source\n  t:\n    uses: demo_sum\n    inptus: {source: s}\n",
                        "did you mean 'inputs'?"),
    "unknown_pipeline_key": ("stage:\n  s:\n    uses: demo_source\n", "pipelines/demo.yaml:1: stage: unknown key 'stage'; did you mean 'stages'?"),
}


@pytest.mark.parametrize("case", sorted(CASES))
def test_validation_errors_are_located(case: str, tmp_path: Path, inproc) -> None:
    text, expected = CASES[case]
    proj = make_project(tmp_path, text)
    code, out, err = inproc(["pipeline", "run", "demo"], proj)
    assert code == 2
    assert expected in err, err
    assert not (proj / ".armstone").exists() and not (proj / "runs").exists()


def test_error_in_an_included_config_file_names_that_file(tmp_path: Path, inproc) -> None:
    proj = make_project(tmp_path, files={"configs/source.yaml": "seed: 4\n\nn: 0\n"})
    code, _, err = inproc(["pipeline", "run", "demo"], proj)
    assert code == 2
    assert "configs/source.yaml:3: source.n: Input should be greater than or equal to 1" in err


@pytest.mark.parametrize("override,expected", [
    ("source.sed=3", "--set:1: source.sed: no key 'sed' in the stage's config; did you mean 'seed'?"),
    ("nosuchstage.x=1", "--set:1: nosuchstage.x: names no stage of this pipeline and no key of any stage"),
    ("total.scale=abc", "--set:1: total.scale: Input should be a valid number"),
    ("source.offset_m=abc", "--set:1: source.offset_m: expected a number in m or a string like '1.5 cm', got 'abc'\n"),
    ("total", "--set:1: expected KEY.PATH=VALUE"),
])
def test_bad_overrides_are_located(override: str, expected: str, tmp_path: Path, inproc) -> None:
    proj = make_project(tmp_path)
    code, _, err = inproc(["pipeline", "run", "demo", "--set", override], proj)
    assert code == 2
    assert expected in err, err
    assert not (proj / ".armstone").exists()


def test_global_override_applies_to_every_stage_with_the_key(tmp_path: Path, inproc) -> None:
    proj = make_project(tmp_path)
    code, out, _ = inproc(["pipeline", "show", "demo", "--set", "seed=7", "--json"], proj)
    assert code == 0
    import json

    assert json.loads(out)["stages"]["source"]["config"]["seed"] == 7


def test_unknown_pipeline_lists_known_ones(tmp_path: Path, inproc) -> None:
    proj = make_project(tmp_path)
    code, _, err = inproc(["pipeline", "run", "nope"], proj)
    assert code == 2 and "no pipeline file 'nope'" in err and "demo.yaml" in err


@pytest.mark.parametrize("where,text,expected", [
    ("file", "n: 4\noffset_m: .inf\n", "configs/source.yaml:2: source.offset_m: Input should be a finite number"),
    ("file", "n: 4\noffset_m: 1e400 mm\n", "configs/source.yaml:2: source.offset_m: Input should be a finite number"),
    ("file", "n: 4\noffset_m: -.inf\n", "configs/source.yaml:2: source.offset_m: Input should be a finite number"),
    ("file", "n: 4\noffset_m: .nan\n", "configs/source.yaml:2: source.offset_m: Input should be a finite number"),
    ("set", "total.scale=1e400", "--set:1: total.scale: Input should be a finite number"),
    ("set", "total.scale=.inf", "--set:1: total.scale: Input should be a finite number"),
    ("set", "source.n=.inf", "--set:1: source.n: Input should be a finite number"),
])
def test_non_finite_numbers_are_refused_where_they_are_set(where: str, text: str, expected: str, tmp_path: Path,
                                                           inproc) -> None:
    proj = make_project(tmp_path, files={"configs/source.yaml": text} if where == "file" else None)
    code, _, err = inproc(["pipeline", "run", "demo", *(["--set", text] if where == "set" else [])], proj)
    assert code == 2
    assert expected in err, err
    assert not (proj / ".armstone").exists()
