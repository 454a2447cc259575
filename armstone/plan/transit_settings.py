"""The tcpp stage's ``transit`` tunables (:class:`TransitSettings`), apart from the transit planner so
the stage's config loads without OMPL's side of the planner."""

from dataclasses import dataclass

from armstone.settings import check_settings, setting


@dataclass(frozen=True)
class TransitSettings:
    """Tunables of a transit, each documented below; the tcpp stage's ``transit`` config is derived
    from them (the motion-check steps come from its ``validity``).

    Attributes
    ----------
    resolution_m, resolution_rad : float
        Dense motion-check steps.
    time_limit_s : float
        RRT-Connect's time limit.
    range_m : float
        RRT-Connect's steering range (SE(2) metric: metres plus radians).
    margin_m : float
        The planning box is the bounding box of the start, the goal and the print, grown by this.
    shortcut_passes : int
    """

    resolution_m: float = 0.02
    resolution_rad: float = 0.02
    time_limit_s: float = setting(30.0, unit="s", gt=0, doc='RRT-Connect time limit per transit, s (chosen here)')
    range_m: float = setting(0.5, unit="m", gt=0, doc='RRT-Connect steering range, m (chosen here)')
    margin_m: float = setting(1.5, unit="m", ge=0,
            doc="planning box: the print's bounds grown by this, m (chosen here: two base lengths)")
    shortcut_passes: int = setting(3, ge=0, doc='shortcut sweeps over the transit (chosen here)')

    def __post_init__(self) -> None:
        check_settings(self)
