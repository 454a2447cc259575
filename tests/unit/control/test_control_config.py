"""The ``mpc:`` config block and the files in configs/mpc/."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import yaml
from pydantic import ValidationError

from armstone.control.settings import MPCSettings
from armstone.stages.mpc_config import MPCConfig

CONFIGS = Path(__file__).resolve().parents[3] / "configs" / "mpc"


def test_defaults_are_the_papers_and_match_the_plain_settings():
    s = MPCConfig().to_settings()
    assert (s.horizon_s, s.ee_position_weight, s.ee_roll_pitch_weight, s.ee_yaw_weight) == (4.0, 250.0, 100.0, 0.0)
    assert (s.base_input_weight, s.arm_velocity_weight, s.barrier_mu, s.barrier_delta, s.region_sigma) == (10.0, 0.1, 5e-3, 1e-4, 25.0)
    assert s == MPCSettings()  # one set of defaults, not two


@pytest.mark.parametrize("mode, w", [("quadratic", 20.0), ("hybrid", 2.0)])
def test_mode_files_give_the_papers_base_weights(mode, w):
    cfg = yaml.safe_load((CONFIGS / "default.yaml").read_text())
    cfg.update(yaml.safe_load((CONFIGS / f"{mode}.yaml").read_text()))
    s = MPCConfig.model_validate(cfg).to_settings()
    assert s.mode == mode and s.w_base == (w, w, w)
    assert MPCConfig(mode=mode).to_settings().w_base == (w, w, w)  # the same without the file


@pytest.mark.parametrize("mode, w", [("quadratic", 20.0), ("hybrid", 2.0)])
def test_overriding_the_mode_of_a_merged_mode_file_brings_that_modes_weight(mode, w):
    """``--set simulate.mpc.mode=...`` (a sweep axis) on a pipeline that merged another mode's file."""
    for other in ("quadratic", "barrier", "hybrid"):
        cfg = yaml.safe_load((CONFIGS / "default.yaml").read_text())
        cfg.update(yaml.safe_load((CONFIGS / f"{other}.yaml").read_text()))
        cfg["mode"] = mode
        assert MPCConfig.model_validate(cfg).to_settings().w_base == (w, w, w), other


def test_the_default_file_gives_the_defaults():
    """configs/mpc/default.yaml carries only what differs from MPCSettings' defaults (none today;
    tests/unit/plan/test_plan_configs.py flags a repeated default), so it parses to them."""
    cfg = yaml.safe_load((CONFIGS / "default.yaml").read_text())
    assert MPCConfig.model_validate(cfg) == MPCConfig()
    assert MPCConfig.model_validate(cfg).to_settings() == MPCConfig().to_settings()


def test_barrier_file_validates():
    cfg = yaml.safe_load((CONFIGS / "default.yaml").read_text())
    cfg.update(yaml.safe_load((CONFIGS / "barrier.yaml").read_text()))
    s = MPCConfig.model_validate(cfg).to_settings()
    assert s.uses_base_regions and not s.uses_base_quadratic


def test_units_and_bad_values():
    assert MPCConfig(dt_first_s="20 ms").dt_first_s == pytest.approx(0.02)
    assert MPCConfig(max_ee_error_m="5 cm").max_ee_error_m == pytest.approx(0.05)
    for bad in ({"dt_first_s": "3 m"}, {"mode": "linear"}, {"n_intervals": 1}, {"nonsense": 1},
                {"dt_first_s": 0.5}, {"base_weights": [1.0, -1.0, 1.0]}, {"arm_velocity_weight": 0.0}):
        with pytest.raises(ValidationError):
            MPCConfig(**bad)


def test_interval_lengths_fill_the_horizon_and_grow():
    for cfg in (MPCConfig(), MPCConfig(n_intervals=12, dt_first_s=None), MPCConfig(n_intervals=50, dt_first_s=0.01)):
        d = cfg.to_settings().interval_lengths()
        assert d.sum() == pytest.approx(cfg.horizon_s)
        assert np.all(np.diff(d) >= -1e-15)
        if cfg.dt_first_s is not None:
            assert d[0] == pytest.approx(cfg.dt_first_s, rel=1e-9)
