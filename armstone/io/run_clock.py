"""One timeline for a whole run: each layer starts where the previous one ended.

A layer's own clock starts at 0 (``SimTrace.t_s``). Logs meant to be read together (the Foxglove
MCAP of each layer, the ROS 2 bag) put layer ``L`` at ``run start + sum of the earlier layers'
durations``, one tick after the previous layer's last sample, so layers line up one after another.
The run start is a configured instant, never the wall clock: the same config gives the same files.
"""

from __future__ import annotations

from collections.abc import Sequence
from datetime import datetime, timezone

#: The default run start (chosen here: a fixed, recognisable instant; set it to when the print ran).
DEFAULT_RUN_START_UTC = "2026-01-01T00:00:00Z"


def run_start_ns(iso_utc: str) -> int:
    """Nanoseconds since the Unix epoch of an ISO 8601 instant (``2026-01-01T00:00:00Z``).

    A time without a zone is read as UTC.

    Raises
    ------
    ValueError
        If ``iso_utc`` is not an ISO 8601 date-time, or is before 1970.
    """
    try:
        t = datetime.fromisoformat(iso_utc.strip().replace("Z", "+00:00"))
    except ValueError as exc:
        raise ValueError(f"{iso_utc!r} is not an ISO 8601 date-time such as 2026-01-01T00:00:00Z") from exc
    if t.tzinfo is None:
        t = t.replace(tzinfo=timezone.utc)
    delta = t - datetime(1970, 1, 1, tzinfo=timezone.utc)
    ns = (delta.days * 86_400 + delta.seconds) * 1_000_000_000 + delta.microseconds * 1_000
    if ns < 0:
        raise ValueError(f"{iso_utc!r} is before 1970-01-01")
    return ns


def layer_starts_ns(durations_s: Sequence[float], dt_s: float, start_ns: int) -> list[int]:
    """Start of each layer on the run's timeline, ns.

    Parameters
    ----------
    durations_s : sequence of float
        Each layer's duration (last sample time minus first), in run order, s.
    dt_s : float
        The sample period: the next layer starts one tick after the previous one's last sample, s.
    start_ns : int
        The run start (:func:`run_start_ns`).
    """
    out, t = [], int(start_ns)
    for d in durations_s:
        out.append(t)
        t = next_layer_start_ns(t, d, dt_s)
    return out


def next_layer_start_ns(start_ns: int, duration_s: float, dt_s: float) -> int:
    """Where the layer after one starting at ``start_ns`` and lasting ``duration_s`` starts, ns."""
    return int(start_ns) + int(round((float(duration_s) + dt_s) * 1e9))
