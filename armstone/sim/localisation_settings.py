"""Settings of the simulated localisation (paper Sec. III-C, VI-A, VI-B), each documented with its
source; the simulate stage's ``localisation:`` block is derived from them (:mod:`armstone.settings`)
and :func:`armstone.sim.localisation.build_localisation` builds the source from them."""

from dataclasses import dataclass, field
from typing import Literal

from armstone.settings import check_settings, setting

LocalisationKind = Literal["external", "odometry", "slam"]
KINDS: tuple[str, ...] = ("external", "odometry", "slam")


@dataclass(frozen=True)
class ExternalTrackingSettings:
    """External tracking (OptiTrack, paper Sec. VI-A)."""

    noise_std_m: float = setting(0.0002, unit="m", ge=0,
            doc="position noise std, m (chosen here: a sub-millimetre motion-capture system)")
    noise_std_rad: float = setting(0.0005, unit="rad", ge=0, doc="yaw noise std, rad (chosen here)")

    def __post_init__(self) -> None:
        check_settings(self)


@dataclass(frozen=True)
class SlamSettings:
    """2-D LiDAR SLAM correcting odometry (paper Sec. III-C, VI-B)."""

    rate_hz: float = setting(2.0, unit="Hz", gt=0,
            doc="map2odom corrections a second (chosen here: slam_toolbox's default 0.5 s between scan matches)")
    noise_std_m: float = setting(0.03, unit="m", ge=0,
            doc="position noise of each correction, m (paper Sec. VI-B: LiDAR error about 3 cm)")
    noise_std_rad: float = setting(0.01, unit="rad", ge=0, doc="yaw noise of each correction, rad (chosen here)")
    map_error_std_m: float = setting(0.01, unit="m", ge=0,
            doc="std of a map error constant over a layer, m (chosen here: layers localised separately do not "
                "overlap, Fig. 10c)")
    map_error_std_rad: float = setting(0.005, unit="rad", ge=0, doc="its yaw part, rad (chosen here)")
    window_s: float = setting(5.0, unit="s", ge=0, doc="moving average over corrections, s (paper Sec. VI-B)")

    def __post_init__(self) -> None:
        check_settings(self)


@dataclass(frozen=True)
class LocalisationSettings:
    """What the controller is told the base pose is; the evaluation sees the truth."""

    kind: LocalisationKind = setting("external",
            doc="external tracking, wheel odometry, or SLAM (paper Sec. VI-A uses external)")
    external: ExternalTrackingSettings = field(default_factory=ExternalTrackingSettings)
    slam: SlamSettings = field(default_factory=SlamSettings)

    def __post_init__(self) -> None:
        if self.kind not in KINDS:
            raise ValueError(f"unknown localisation {self.kind!r}; use external, odometry or slam")
        check_settings(self)
