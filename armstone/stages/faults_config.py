"""The simulate stage's ``faults:`` block: events to inject, their detection, the recovery.

Each block is derived from the domain's settings (:class:`armstone.sim.fault_settings.FaultEvent`,
:class:`armstone.sim.fault_settings.DetectionSettings`, :class:`armstone.sim.fault_settings.RecoverySettings`),
which hold every default, unit, bound and source. No events (the default) is the simulation
without faults, file for file. A recovery re-plans with the plan's inputs: the stage's ``irm``
input (the reachability map) and the smooth input's ``validity.json``.
"""

from pydantic import Field

from armstone.pipeline.settings_model import config_model, settings_from
from armstone.pipeline.stage import StageConfig
from armstone.sim.fault_settings import DetectionSettings, FaultEvent, RecoverySettings

FaultEventConfig = config_model(FaultEvent, "FaultEventConfig", __name__)
DetectionConfig = config_model(DetectionSettings, "DetectionConfig", __name__)
RecoveryConfig = config_model(RecoverySettings, "RecoveryConfig", __name__)


class FaultsConfig(StageConfig):
    """Faults mid-print (configs/sim/faults/*.yaml): what happens, how it is noticed, how the layer recovers."""

    events: list[FaultEventConfig] = Field(default_factory=list, description="the faults, each in its layer at its "
                                           "time (armstone.sim.faults); none by default")
    detection: DetectionConfig = DetectionConfig()
    recovery: RecoveryConfig = RecoveryConfig()


def fault_run(cfg: FaultsConfig):
    """The domain's :class:`armstone.sim.recovery.FaultRun`, or None without events."""
    from armstone.sim.recovery import FaultRun

    if not cfg.events:
        return None
    return FaultRun(tuple(settings_from(FaultEvent, e) for e in cfg.events), settings_from(DetectionSettings, cfg.detection),
                    settings_from(RecoverySettings, cfg.recovery))


def replan_source(cfg: FaultsConfig, ctx, seed: int, layers: list[int]):
    """Where the recoveries re-plan from (:class:`armstone.sim.layer_run.ReplanSource`), or None
    without events or with recovery off.

    Raises
    ------
    InputError
        An event in a layer not simulated, or a recovery without the ``irm`` input.
    """
    from armstone.errors import InputError
    from armstone.plan.problem import ValiditySpec
    from armstone.plan.regions import FeasibleRegions
    from armstone.plan.regions_settings import RegionSettings
    from armstone.plan.replan import RegionParams
    from armstone.sim.layer_run import ReplanSource

    for i, e in enumerate(cfg.events):
        if e.layer not in layers:
            raise InputError(f"fault {i} ({e.kind}) is in layer {e.layer}, which this run does not simulate "
                             f"(layers {layers})", key=f"faults.events.{i}.layer")
    if not cfg.events or not cfg.recovery.enabled:
        return None
    if ctx.inputs.get("irm") is None or ctx.inputs.get("regions") is None:
        raise InputError("faults.recovery re-plans the rest of a layer with the plan's machinery: wire the 'irm' "
                         "and 'regions' inputs (or set faults.recovery.enabled: false)", key="faults.recovery")
    smooth_dir = ctx.input("smooth").checked_dir()
    regions_dir = ctx.input("regions").checked_dir()
    reg = FeasibleRegions.load_layer(regions_dir, cfg.events[0].layer)
    params = RegionParams(reg.epsilon[0], reg.epsilon[1], reg.cap[0], reg.cap[1], RegionSettings().extra_spacing_m,
                          reg.shape)
    return ReplanSource(str(ctx.input("task").checked_dir()), str(ctx.input("irm").checked_dir()),
                        str(ctx.input("robot").checked_dir()), ValiditySpec.load_dir(smooth_dir), params, seed)
