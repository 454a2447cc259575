"""The stage configs: every key documented with where its default comes from, and the files in
configs/ carry only what differs from the defaults (for the blocks derived from domain settings)."""

from __future__ import annotations

from pathlib import Path

import typing

import pytest
import yaml
from pydantic import BaseModel

from armstone.pipeline.settings_model import derived_from
from armstone.stages.faults_config import FaultsConfig
from armstone.stages.irm import IrmConfig
from armstone.stages.mpc_config import MPCConfig
from armstone.stages.regions import RegionsConfig
from armstone.stages.robot import RobotConfig
from armstone.stages.simulate import LocalisationConfig, SimulateConfig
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


def _sub_model(annotation) -> type[BaseModel] | None:
    for tp in (annotation, *typing.get_args(annotation)):
        if isinstance(tp, type) and issubclass(tp, BaseModel):
            return tp
    return None


def repeated_defaults(model: type[BaseModel], data: dict, prefix: str = ""):
    """The dotted keys of ``data`` (a config file for ``model``) whose value, parsed, equals the
    default of a block derived from a domain settings dataclass."""
    for key, value in data.items():
        f = model.model_fields.get(key)
        if f is None:
            continue  # unknown keys are refused by the model itself
        sub = _sub_model(f.annotation)
        if sub is not None and isinstance(value, dict):
            yield from repeated_defaults(sub, value, f"{prefix}{key}.")
        elif derived_from(model) is not None and getattr(model.model_validate({key: value}), key) == getattr(model(), key):
            yield f"{prefix}{key}"


#: Preset files name the choice they are on purpose, even where it is the default: merged after
#: another preset of the same choice, they must win.
_PRESET_KEYS = {"mpc/hybrid.yaml": {"mode"}, "mpc/quadratic.yaml": {"mode"}, "mpc/barrier.yaml": {"mode"},
                "sim/localisation/external.yaml": {"kind"}, "sim/ideal.yaml": {"localisation.kind"}}


def _config_files():
    for path in sorted((ROOT / "configs").rglob("*.yaml")):
        rel = path.relative_to(ROOT / "configs").as_posix()
        if rel.startswith("tcpp/smooth"):
            yield rel, SmoothConfig
        elif rel.startswith("tcpp/regions"):
            yield rel, RegionsConfig
        elif rel.startswith("tcpp/"):
            yield rel, TcppConfig
        elif rel.startswith("irm/"):
            yield rel, IrmConfig
        elif rel.startswith("mpc/"):
            yield rel, MPCConfig
        elif rel.startswith("sim/localisation/"):
            yield rel, LocalisationConfig
        elif rel.startswith("sim/faults/"):
            yield rel, FaultsConfig
        elif rel.startswith("sim/"):
            yield rel, SimulateConfig
        elif rel.startswith("robot/"):
            yield rel, RobotConfig
        else:
            raise AssertionError(f"configs/{rel}: which stage config does it belong to? (add it here)")


@pytest.mark.parametrize("rel, model", list(_config_files()), ids=lambda v: v if isinstance(v, str) else "")
def test_config_files_never_repeat_a_default(rel, model):
    """A config file carries only what differs from the defaults (whose source is in the settings
    dataclass's field documentation): a key equal to its default, in a block derived from a domain
    settings dataclass, is flagged."""
    data = yaml.safe_load((ROOT / "configs" / rel).read_text()) or {}
    model.model_validate(data)
    repeated = [k for k in repeated_defaults(model, data) if k not in _PRESET_KEYS.get(rel, set())]
    assert not repeated, f"configs/{rel} repeats the defaults of {repeated}: remove them (their source is in `armstone stages`)"


def test_a_repeated_default_is_flagged():
    assert list(repeated_defaults(TcppConfig, {"planner": {"range": 1.0, "goal_bias": 0.5}})) == ["planner.range"]
    assert list(repeated_defaults(SimulateConfig, {"errors": {"sag": {"max_drop_m": 0.004}}})) == ["errors.sag.max_drop_m"]
    assert list(repeated_defaults(MPCConfig, {"horizon_s": 4.0, "n_intervals": 31})) == ["horizon_s"]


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
    assert pipe["stages"]["plan-paper"]["config"] == "configs/tcpp/paper.yaml"
    assert {"include": "configs/mpc/paper.yaml", "at": "mpc"} in pipe["stages"]["sim-paper"]["config"]
    assert {"include": "configs/mpc/paper.yaml", "at": "mpc"} not in pipe["stages"]["sim-default"]["config"]
