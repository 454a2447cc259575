"""The stage configs: every key documented with where its default comes from, and the files in
configs/tcpp/ repeat the defaults (so they read as the full story)."""

from __future__ import annotations

from pathlib import Path

import pytest
import yaml
from pydantic import BaseModel

from armstone.stages.regions import RegionsConfig
from armstone.stages.smooth import SmoothConfig
from armstone.stages.tcpp import TcppConfig

ROOT = Path(__file__).resolve().parents[3]


def _fields(model: type[BaseModel], prefix: str = ""):
    for name, f in model.model_fields.items():
        ann = f.annotation
        if isinstance(ann, type) and issubclass(ann, BaseModel):
            yield from _fields(ann, f"{prefix}{name}.")
        else:
            yield f"{prefix}{name}", f


@pytest.mark.parametrize("model", [TcppConfig, SmoothConfig, RegionsConfig])
def test_every_key_is_documented(model):
    for name, f in _fields(model):
        assert f.description, f"{model.__name__}.{name} has no description"


@pytest.mark.parametrize("path, model", [("default.yaml", TcppConfig), ("smooth.yaml", SmoothConfig),
                                         ("regions.yaml", RegionsConfig)])
def test_config_files_repeat_the_defaults(path, model):
    data = yaml.safe_load((ROOT / "configs" / "tcpp" / path).read_text())
    assert model.model_validate(data) == model()
    # and name every key
    flat = {k for k, _ in _fields(model)}
    def keys(d, prefix=""):
        for k, v in d.items():
            if isinstance(v, dict):
                yield from keys(v, f"{prefix}{k}.")
            else:
                yield f"{prefix}{k}"
    assert set(keys(data)) == flat


def test_unknown_keys_and_bad_units_are_refused():
    with pytest.raises(ValueError):
        TcppConfig.model_validate({"planner": {"rang": 1.0}})
    assert TcppConfig.model_validate({"validity": {"motion_resolution_m": "2 cm"}}).validity.motion_resolution_m == 0.02
    with pytest.raises(ValueError):
        TcppConfig.model_validate({"validity": {"motion_resolution_m": "2 s"}})


@pytest.mark.parametrize("path, model", [("paper.yaml", TcppConfig), ("smooth-paper.yaml", SmoothConfig),
                                         ("regions-paper.yaml", RegionsConfig)])
def test_the_paper_preset_files_load_and_differ_from_the_defaults(path, model):
    data = yaml.safe_load((ROOT / "configs" / "tcpp" / path).read_text())
    cfg = model.model_validate(data)
    assert cfg != model()


def test_the_paper_preset_carries_the_authors_numbers():
    load = lambda name: yaml.safe_load((ROOT / "configs" / "tcpp" / name).read_text())  # noqa: E731
    t = TcppConfig.model_validate(load("paper.yaml"))
    assert t.validity.footprint_margin_m == 0.075 and t.validity.footprint_probe_m == 0.03
    assert t.validity.footprint_probe_rad == 0.03 and t.validity.ri_bound == 0.4
    s = SmoothConfig.model_validate(load("smooth-paper.yaml"))
    assert s.relax_sampling == "gaussian_gap" and not s.relax_s_in_cost
    r = RegionsConfig.model_validate(load("regions-paper.yaml"))
    assert r.shape == "symmetric" and r.ri_bound == 0.3 and r.cap_m == 0.225
    pipe = yaml.safe_load((ROOT / "pipelines" / "bowtie-paper.yaml").read_text())
    assert pipe["stages"]["plan"]["config"] == "configs/tcpp/paper.yaml"
    assert {"include": "configs/mpc/paper.yaml", "at": "mpc"} in pipe["stages"]["simulate"]["config"]
