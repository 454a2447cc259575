"""What a simulated layer says it ran, in its trace's ``meta``: written by :func:`run_meta`, read by
:meth:`RunLabels.of_trace` (the evaluation labels its tables and legends with it), so both sides
spell the keys once, here.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

from armstone.errors import ArtifactContentError

#: The keys :func:`run_meta` writes and :meth:`RunLabels.of_trace` requires.
RUN_META_KEYS = ("mode", "localisation", "seed", "region_frame", "error_sources", "delay_compensation")


def run_meta(mode: str, localisation: str, seed: int, region_frame: str, error_sources: list[str],
             delay_compensation: str) -> dict[str, Any]:
    """The trace's ``meta`` entries that label a run (the loop adds ``dt_s`` and ``delay_ticks``)."""
    return {"mode": mode, "localisation": localisation, "seed": seed, "region_frame": region_frame,
            "error_sources": list(error_sources), "delay_compensation": delay_compensation}


@dataclass(frozen=True)
class RunLabels:
    """How a simulation is labelled in tables and legends.

    Attributes
    ----------
    mode : str
        The MPC's base-reference mode.
    localisation : str
        ``external``, ``odometry`` or ``slam``.
    error_sources : tuple of str
        The plant's error sources that were on, sorted.
    region_frame : str
        Axes of the regions' r_x, r_y (``world`` or ``reference``).
    delay : str
        ``"arm 50 ms, base 60 ms, predict"``: the sensing-to-acting delays and their compensation.
    """

    mode: str
    localisation: str
    error_sources: tuple[str, ...]
    region_frame: str
    delay: str

    @classmethod
    def of_trace(cls, meta: dict[str, Any], path: Path | str = "trace.npz") -> RunLabels:
        """Read from a :class:`~armstone.sim.SimTrace`'s ``meta`` (``path``: its file, for the error).

        Raises
        ------
        ArtifactContentError
            If ``meta`` lacks one of :data:`RUN_META_KEYS` other than ``seed``.
        """
        for key in ("mode", "localisation", "region_frame", "error_sources", "delay_compensation"):
            if key not in meta:
                raise ArtifactContentError("the simulated layer's run description (trace meta)", Path(path),
                                           f"meta.{key}", sorted(meta))
        return cls(str(meta["mode"]), str(meta["localisation"]), tuple(sorted(str(x) for x in meta["error_sources"])),
                   str(meta["region_frame"]), delay_label(meta))

    def as_dict(self) -> dict[str, Any]:
        """The labels as ``evaluation.json`` stores them."""
        return {"mode": self.mode, "localisation": self.localisation, "error_sources": list(self.error_sources),
                "region_frame": self.region_frame, "delay": self.delay}


def delay_label(meta: dict[str, Any]) -> str:
    """``"arm 50 ms, base 60 ms, predict"``: the trace's sensing-to-acting delays and their compensation."""
    ticks = meta.get("delay_ticks")
    if not isinstance(ticks, dict):
        return "none recorded"
    ms = 1e3 * float(meta.get("dt_s", 0.01))
    compute = ticks.get("compute", 0)
    c = 0 if compute == "measured" else int(compute)
    arm = (ticks.get("arm_measurement", 0) + c + ticks.get("arm_actuation", 0)) * ms
    base = (ticks.get("base_measurement", 0) + c + ticks.get("base_actuation", 0)) * ms
    extra = " + measured compute" if compute == "measured" else ""
    return f"arm {arm:.0f} ms, base {base:.0f} ms{extra}, {meta.get('delay_compensation', 'none')}"
