"""Physical quantities in configs: a number in SI units, or a string with a unit.

``print_speed: 0.03`` and ``print_speed: "3 cm/s"`` both give 0.03 m/s; ``"3 s"`` for a speed is an
error that names the units the key accepts. Fields annotated with these types show their unit in
``armstone stages``::

    class Cfg(StageConfig):
        speed_mps: MetresPerSecond = Field(0.03, description="print speed (paper Sec. VI)")
"""

from __future__ import annotations

import inspect
import math
import re
from dataclasses import dataclass
from typing import Annotated, Any

from pydantic import BeforeValidator

_NUMBER = r"[-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?"
_QUANTITY = re.compile(rf"^\s*({_NUMBER})\s*([A-Za-z/%^0-9]*)\s*$")


@dataclass(frozen=True)
class Unit:
    """Marker carried by an ``Annotated`` config type: the SI unit and accepted spellings."""

    si: str
    table: tuple[tuple[str, float], ...]

    @property
    def factors(self) -> dict[str, float]:
        return dict(self.table)

    def parse(self, value: Any) -> float:
        if isinstance(value, bool):
            raise ValueError(f"expected a number in {self.si} or a string like '1.5 {self._example()}'")
        if isinstance(value, int | float):
            return float(value)
        if isinstance(value, str):
            m = _QUANTITY.match(value)
            if m:
                number, unit = float(m.group(1)), m.group(2) or self.si
                if unit in self.factors:
                    return number * self.factors[unit]
                raise ValueError(
                    f"unit {unit!r} is not a unit of {self.si}; use one of {', '.join(self.factors)}"
                )
        raise ValueError(f"expected a number in {self.si} or a string like '1.5 {self._example()}', got {value!r}")

    def _example(self) -> str:
        return next(u for u in self.factors if u != self.si) if len(self.factors) > 1 else self.si


def _quantity(unit: Unit) -> Any:
    def parse(value: Any) -> float:
        return unit.parse(value)

    # pydantic reads a validator's signature (does it take ``info``?) for every field using it:
    # once here instead of at each of the ~200 quantity fields the stage configs declare
    parse.__signature__ = inspect.signature(parse)  # type: ignore[attr-defined]
    return Annotated[float, BeforeValidator(parse), unit]


_DEG = math.pi / 180.0
METRE = Unit("m", tuple({"m": 1.0, "cm": 1e-2, "mm": 1e-3, "km": 1e3}.items()))
SECOND = Unit("s", tuple({"s": 1.0, "ms": 1e-3, "us": 1e-6, "min": 60.0, "h": 3600.0}.items()))
RADIAN = Unit("rad", tuple({"rad": 1.0, "deg": _DEG, "mrad": 1e-3}.items()))
METRE_PER_SECOND = Unit("m/s", tuple({"m/s": 1.0, "cm/s": 1e-2, "mm/s": 1e-3, "mm/min": 1e-3 / 60.0}.items()))
RADIAN_PER_SECOND = Unit("rad/s", tuple({"rad/s": 1.0, "deg/s": _DEG}.items()))
METRE_PER_SECOND2 = Unit("m/s^2", tuple({"m/s^2": 1.0, "cm/s^2": 1e-2, "mm/s^2": 1e-3}.items()))
HERTZ = Unit("Hz", tuple({"Hz": 1.0, "kHz": 1e3}.items()))

Metres = _quantity(METRE)
Seconds = _quantity(SECOND)
Radians = _quantity(RADIAN)
MetresPerSecond = _quantity(METRE_PER_SECOND)
RadiansPerSecond = _quantity(RADIAN_PER_SECOND)
MetresPerSecond2 = _quantity(METRE_PER_SECOND2)
Hertz = _quantity(HERTZ)


def unit_of(metadata: list[Any]) -> str | None:
    """The SI unit named by a field's metadata, if it is a quantity."""
    for m in metadata:
        if isinstance(m, Unit):
            return m.si
    return None
