"""The loop's delays in policy ticks (:class:`LoopLatency`) and how a delay in seconds becomes ticks
(:func:`ticks_of`): plain numbers, apart from the compensation (:mod:`armstone.control.delay`) so the
simulate stage's ``delay:`` config loads without it."""

import math
from dataclasses import dataclass

#: Longest delay the history can replay, ticks (5.12 s at 100 Hz; the validation keeps delays far below).
HISTORY_TICKS = 512


@dataclass(frozen=True)
class LoopLatency:
    """The loop's delays as the controller assumes them, in policy ticks (all >= 0).

    Attributes
    ----------
    dt_s : float
        Policy tick, s (the plant's step).
    arm_measurement, base_measurement : int
        Age of the arm's joint reading and of the base pose estimate when the controller reads them.
    compute : int
        Ticks from the state a solve starts from to the tick its policy is in force.
    arm_actuation, base_actuation : int
        Ticks from sending a command to the first tick its subsystem can hold it.
    """

    dt_s: float
    arm_measurement: int = 0
    base_measurement: int = 0
    compute: int = 0
    arm_actuation: int = 0
    base_actuation: int = 0

    def __post_init__(self) -> None:
        if not self.dt_s > 0:
            raise ValueError(f"dt_s must be > 0, got {self.dt_s}")
        for name in ("arm_measurement", "base_measurement", "compute", "arm_actuation", "base_actuation"):
            v = getattr(self, name)
            if not 0 <= v < HISTORY_TICKS // 2:
                raise ValueError(f"{name} = {v} ticks is outside [0, {HISTORY_TICKS // 2})")

    @property
    def any(self) -> bool:
        return bool(self.arm_measurement or self.base_measurement or self.compute or self.arm_actuation
                    or self.base_actuation)

    def total_ms(self) -> tuple[float, float]:
        """Sensing-to-acting delay of the arm and of the base loop, ms (the hold's sampling excluded)."""
        arm = self.arm_measurement + self.compute + self.arm_actuation
        base = self.base_measurement + self.compute + self.base_actuation
        return arm * self.dt_s * 1e3, base * self.dt_s * 1e3


def ticks_of(delay_s: float, dt_s: float) -> int:
    """A delay in whole ticks, rounded up: what is late by any part of a tick waits for the next one."""
    if not (math.isfinite(delay_s) and delay_s >= 0):
        raise ValueError(f"a delay must be finite and >= 0 s, got {delay_s}")
    return int(math.ceil(delay_s / dt_s - 1e-9))
