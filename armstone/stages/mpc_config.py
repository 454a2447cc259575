"""The ``mpc:`` config block, derived from :class:`armstone.control.settings.MPCSettings` (which
holds each tunable's default, unit, bounds and where its default comes from).

The simulate stage nests it (``mpc: {include: configs/mpc/default.yaml}`` plus a mode file from
``configs/mpc/``) and hands ``to_settings()`` to :class:`armstone.control.WholeBodyMPC`.
"""

from pydantic import model_validator

from armstone.control.settings import MPCSettings
from armstone.pipeline.settings_model import config_model, settings_from
from armstone.pipeline.stage import StageConfig


class _MPCBlock(StageConfig):
    """What the derived ``mpc:`` block adds to the fields of :class:`MPCSettings`."""

    @model_validator(mode="after")
    def _domain_checks(self):
        self.to_settings()  # MPCSettings' checks across fields (the grid fits the horizon), a ValueError here
        return self

    def to_settings(self) -> MPCSettings:
        """The :class:`armstone.control.settings.MPCSettings` this block describes."""
        return settings_from(MPCSettings, self)


MPCConfig = config_model(MPCSettings, "MPCConfig", __name__, doc="Whole-body MPC (paper Sec. III-B, IV-B, V).", base=_MPCBlock)
