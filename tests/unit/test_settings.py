"""One settings definition: the domain dataclass's fields carry default, unit, bounds and docs, and the
stage configs derived from them agree with the domain by construction."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import pytest
from pydantic import ValidationError

from armstone.control.delay_settings import BaseMeasurementDelays, DelaySettings
from armstone.control.settings import MPCSettings
from armstone.pipeline.settings_model import config_model, settings_from
from armstone.plan.regions_settings import RegionSettings
from armstone.plan.smooth_settings import SmoothSettings
from armstone.plan.tcpp_settings import TcppSettings
from armstone.plan.transit_settings import TransitSettings
from armstone.reach.map_settings import MapSettings
from armstone.settings import check_settings, setting
from armstone.sim.fault_settings import DetectionSettings, FaultEvent, RecoverySettings
from armstone.stages.faults_config import DetectionConfig, FaultEventConfig, RecoveryConfig
from armstone.stages.irm import IrmConfig
from armstone.sim.plant_settings import ArmSag, BreakawayFriction, JitterParams, ServoParams, WheelSlip
from armstone.sim.extruder_settings import ExtruderSettings
from armstone.stages.mpc_config import MPCConfig
from armstone.stages.regions import RegionsConfig
from armstone.sim.localisation_settings import ExternalTrackingSettings, LocalisationSettings, SlamSettings
from armstone.stages.simulate import BaseMeasurementDelayConfig, DelayConfig, delay_settings
from armstone.stages.simulate import ExternalConfig, LocalisationConfig, SlamConfig, localisation_settings
from armstone.stages.simulate import ExtruderConfig, FrictionConfig, JitterConfig, SagConfig, ServoConfig, SlipConfig
from armstone.stages.smooth import SmoothConfig
from armstone.stages.tcpp import PlannerConfig, TransitConfig


@dataclass(frozen=True)
class _Demo:
    step_m: float = setting(0.02, unit="m", gt=0, doc="a step, m (chosen here)")
    count: int = setting(3, ge=1, le=10, doc="how many (chosen here)")
    weights: tuple[float, float] = setting((1.0, 0.5), ge=0, doc="two weights (chosen here)")
    scratch: int = 0

    def __post_init__(self) -> None:
        check_settings(self)


def test_the_domain_checks_its_own_bounds() -> None:
    with pytest.raises(ValueError, match=r"_Demo.count = 0: must be ge 1, le 10"):
        _Demo(count=0)
    with pytest.raises(ValueError, match="_Demo.weights"):
        _Demo(weights=(1.0, -1.0))
    with pytest.raises(ValueError, match="step_m"):
        _Demo(step_m=float("nan"))


def test_a_derived_config_has_the_domains_defaults_units_bounds_and_docs() -> None:
    Cfg = config_model(_Demo, "DemoConfig", __name__, exclude=("scratch",))
    assert list(Cfg.model_fields) == ["step_m", "count", "weights"]
    assert Cfg.model_fields["count"].description == "how many (chosen here)"
    assert Cfg.model_validate({"step_m": "3 cm"}).step_m == pytest.approx(0.03)
    with pytest.raises(ValidationError):
        Cfg.model_validate({"count": 11})
    with pytest.raises(ValidationError):
        Cfg.model_validate({"step_m": "3 s"})
    demo = settings_from(_Demo, Cfg.model_validate({"weights": [2.0, 1.0]}), scratch=7)
    assert demo == _Demo(weights=(2.0, 1.0), scratch=7)


def test_an_undocumented_field_is_refused() -> None:
    with pytest.raises(TypeError, match="scratch"):
        config_model(_Demo, "DemoConfig", __name__)


def test_settings_from_refuses_a_config_not_derived_from_the_class() -> None:
    Other = config_model(_Demo, "Other", __name__, exclude=("scratch", "count"))
    with pytest.raises(TypeError, match="count"):
        settings_from(_Demo, Other())


@pytest.mark.parametrize("cls, config, excluded", [
    (MapSettings, IrmConfig, {"memory_limit_bytes"}),
    (TcppSettings, PlannerConfig, set()),
    (TransitSettings, TransitConfig, {"resolution_m", "resolution_rad"}),
    (SmoothSettings, SmoothConfig, set()),
    (MPCSettings, MPCConfig, set()),
    (BreakawayFriction, FrictionConfig, set()),
    (WheelSlip, SlipConfig, set()),
    (ArmSag, SagConfig, set()),
    (JitterParams, JitterConfig, set()),
    (ServoParams, ServoConfig, set()),
    (RegionSettings, RegionsConfig, set()),
    (BaseMeasurementDelays, BaseMeasurementDelayConfig, set()),
    (DelaySettings, DelayConfig, {"base_measurement_s"}),
    (ExternalTrackingSettings, ExternalConfig, set()),
    (SlamSettings, SlamConfig, set()),
    (ExtruderSettings, ExtruderConfig, set()),
    (LocalisationSettings, LocalisationConfig, {"external", "slam"}),
    (FaultEvent, FaultEventConfig, set()),
    (DetectionSettings, DetectionConfig, set()),
    (RecoverySettings, RecoveryConfig, set()),
])
def test_stage_configs_are_the_domain_settings(cls, config, excluded) -> None:
    domain = {f.name: f for f in dataclasses.fields(cls) if f.name not in excluded}
    for name, f in domain.items():
        assert name in config.model_fields, f"{config.__name__} lacks {cls.__name__}.{name}"
        assert config.model_fields[name].description == f.metadata["doc"]
    defaults = config()
    built = settings_from(cls, defaults, **{k: getattr(cls(), k) for k in excluded})
    assert built == cls()  # the stage's defaults are the domain's


def test_the_mpc_needs_two_intervals_in_the_domain_as_at_the_door() -> None:
    """One interval with a first interval shorter than the horizon has no geometric grid (the
    bisection on the growth ratio never brackets it): both the domain and the config refuse it."""
    with pytest.raises(ValueError, match="n_intervals"):
        MPCSettings(n_intervals=1, dt_first_s=0.5)
    with pytest.raises(ValidationError, match="n_intervals"):
        MPCConfig(n_intervals=1)
    with pytest.raises(ValidationError, match="exceeds horizon_s"):  # the domain's check across fields, at the door
        MPCConfig(n_intervals=200)


def test_the_regions_settings_refuse_what_their_config_refuses() -> None:
    with pytest.raises(ValueError, match="shape"):
        RegionSettings(shape="round")
    with pytest.raises(ValueError, match="ri_bound"):
        RegionSettings(ri_bound=1.5)
    with pytest.raises(ValidationError):
        RegionsConfig(ri_bound=1.5)
    assert settings_from(RegionSettings, RegionsConfig(epsilon_m="2.5 cm", ri_bound=0.3)) == RegionSettings(
        epsilon_m=0.025, ri_bound=0.3)


def test_the_delays_count_in_ticks_in_the_domain() -> None:
    """50 ms joint reading -> arm, 60 ms base pose -> base with external tracking (DelaySettings' doc)."""
    lat = delay_settings(DelayConfig()).latency("slam", 0.01)
    assert (lat.arm_measurement, lat.base_measurement, lat.compute, lat.arm_actuation, lat.base_actuation) == (1, 2, 3, 1, 2)
    assert DelaySettings().latency("external", 0.01).base_measurement == 1
    cfg = DelayConfig.model_validate({"compute_s": "15 ms", "base_measurement_s": {"slam": 0.05}})
    assert delay_settings(cfg) == DelaySettings(compute_s=0.015, base_measurement_s=BaseMeasurementDelays(slam=0.05))
    with pytest.raises(ValueError, match="localisation"):
        DelaySettings().latency("gps", 0.01)
    with pytest.raises(ValidationError):
        DelayConfig(compute_s=2.0)


def test_the_localisation_block_builds_the_domain_settings_by_field_not_by_name() -> None:
    cfg = LocalisationConfig.model_validate({"kind": "slam", "slam": {"window_s": "2 s"}, "external": {"noise_std_m": 0.0}})
    assert localisation_settings(cfg) == LocalisationSettings(kind="slam", slam=SlamSettings(window_s=2.0),
                                                              external=ExternalTrackingSettings(noise_std_m=0.0))
    with pytest.raises(ValidationError):
        LocalisationConfig(kind="gps")
