"""What a pipeline requires of its stages' results, checked after the run.

A stage entry may list requirements on its metrics::

    simulate:
      uses: simulate
      require: ["layer*.diverged == 0"]     # METRIC_GLOB OP NUMBER; OP one of == != < <= > >=

A result that breaks one is still a result: every stage runs, is stored and reported; then the run
exits 3 and names each broken requirement by file and line. Requirements are not part of a
stage's key (they judge a result; they do not change it). A glob that matches no metric is
broken too, so a renamed metric cannot pass unnoticed.
"""

from __future__ import annotations

import fnmatch
import math
import operator
import re
from collections.abc import Mapping
from dataclasses import dataclass

from armstone.errors import InputError
from armstone.pipeline.yamlsrc import Loc

_OPS = {"==": operator.eq, "!=": operator.ne, "<=": operator.le, ">=": operator.ge, "<": operator.lt, ">": operator.gt}
_FORM = re.compile(r"^\s*(?P<glob>[A-Za-z0-9_.*?\[\]-]+)\s*(?P<op>==|!=|<=|>=|<|>)\s*(?P<value>\S+)\s*$")


@dataclass(frozen=True)
class Requirement:
    """One ``METRIC_GLOB OP NUMBER`` of a stage, with where it was written."""

    stage: str
    text: str
    glob: str
    op: str
    value: float
    loc: Loc

    @classmethod
    def parse(cls, stage: str, text: str, loc: Loc) -> Requirement:
        """Read one requirement; an :class:`InputError` at ``loc`` says what a requirement looks like."""
        m = _FORM.match(str(text))
        if m is None:
            raise InputError(f"a requirement is METRIC_GLOB OP NUMBER (OP one of {', '.join(_OPS)}), "
                             f"e.g. 'layer*.diverged == 0'; got {text!r}", file=loc.file, line=loc.line,
                             key=f"{stage}.require")
        try:
            value = float(m["value"])
        except ValueError:
            value = math.nan
        if not math.isfinite(value):
            raise InputError(f"the bound of {text!r} must be a finite number, got {m['value']!r}", file=loc.file,
                             line=loc.line, key=f"{stage}.require")
        return cls(stage, str(text).strip(), m["glob"], m["op"], value, loc)

    def broken(self, metrics: Mapping[str, float]) -> list[str]:
        """What breaks this requirement in ``metrics`` (the stage's own, unprefixed); empty if it holds."""
        names = sorted(k for k in metrics if fnmatch.fnmatchcase(k, self.glob))
        if not names:
            return [f"no metric of {self.stage} matches {self.glob!r}"]
        test = _OPS[self.op]
        return [f"{self.stage}.{k} = {metrics[k]:g}, required {self.op} {self.value:g}"
                for k in names if not test(float(metrics[k]), self.value)]

    def located(self, what: str) -> str:
        head = self.loc.file if self.loc.line is None else f"{self.loc.file}:{self.loc.line}"
        return f"{head}: {self.stage}.require: {what}"


def broken_requirements(requirements: Mapping[str, list[Requirement]],
                        metrics: Mapping[str, Mapping[str, float]]) -> list[str]:
    """Every broken requirement of the stages that have metrics in this run, as located lines."""
    out: list[str] = []
    for stage, reqs in requirements.items():
        if stage not in metrics:
            continue
        for r in reqs:
            out.extend(r.located(w) for w in r.broken(metrics[stage]))
    return out
