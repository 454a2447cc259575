"""Console output of a run: rich bars on a terminal, plain lines otherwise, and the run log.

Stages see only :class:`Progress` (``with ctx.progress.task("layers", total=5, unit="layer") as
bar: bar.advance()``) and a :class:`logging.Logger`; the :class:`Reporter` decides how it shows.
"""

from __future__ import annotations

import contextlib
import logging
import sys
import time
from collections.abc import Iterator
from pathlib import Path
from typing import Any

from armstone.pipeline.plainout import plain_line, plain_stream, write_line

_PLAIN_EVERY_S = 10.0


def _fmt_rate(rate: float, unit: str) -> str:
    return f"{rate:.3g} {unit}/s" if rate >= 0.01 else f"{1.0 / rate:.3g} s/{unit}" if rate > 0 else "-"


class Bar:
    """One unit of progress reporting inside a stage."""

    def __init__(self, reporter: Reporter, desc: str, total: float | None, unit: str) -> None:
        self.reporter, self.desc, self.total, self.unit = reporter, desc, total, unit
        self.completed = 0.0
        self.t0 = time.monotonic()
        self._last_plain = self.t0
        self._printed = 0.0
        self._task: Any = None
        if reporter.rich is not None:
            self._task = reporter.rich.add_task(f"  {desc}", total=total, unit=unit)

    def advance(self, n: float = 1.0) -> None:
        self.update(self.completed + n)

    def describe(self, desc: str) -> None:
        """Rename the bar (say which layer is running)."""
        self.desc = desc
        if self._task is not None:
            self.reporter.rich.update(self._task, description=f"  {desc}")

    def update(self, completed: float) -> None:
        self.completed = completed
        if self._task is not None:
            self.reporter.rich.update(self._task, completed=completed)
            return
        if self.reporter.quiet:
            return
        now = time.monotonic()
        if now - self._last_plain >= _PLAIN_EVERY_S:
            self._last_plain = now
            self._printed = completed
            self.reporter.line(self._plain_text(now))

    def _plain_text(self, now: float) -> str:
        dt = max(now - self.t0, 1e-9)
        rate = self.completed / dt
        total = f"/{self.total:g}" if self.total else ""
        eta = ""
        if self.total and rate > 0:
            eta = f", ETA {max(self.total - self.completed, 0) / rate:.0f} s"
        return f"    {self.desc}: {self.completed:g}{total} {self.unit} ({_fmt_rate(rate, self.unit)}{eta})"

    def close(self) -> None:
        if self._task is not None:
            self.reporter.rich.remove_task(self._task)
        elif not self.reporter.quiet and self.completed and self._printed != self.completed:
            self.reporter.line(self._plain_text(time.monotonic()))


class Progress:
    """What a stage uses to report progress."""

    def __init__(self, reporter: Reporter) -> None:
        self.reporter = reporter

    @contextlib.contextmanager
    def task(self, desc: str, total: float | None = None, unit: str = "it") -> Iterator[Bar]:
        bar = Bar(self.reporter, desc, total, unit)
        try:
            yield bar
        finally:
            bar.close()


class _RateColumn:
    """Rate in the task's own unit (layers/s, s/s...)."""

    def __new__(cls) -> Any:
        from rich.progress import ProgressColumn
        from rich.text import Text

        class RateColumn(ProgressColumn):
            def render(self, task: Any) -> Text:
                speed = task.finished_speed or task.speed
                unit = task.fields.get("unit", "it")
                return Text(_fmt_rate(speed, unit) if speed else "", style="progress.data.speed")

        return RateColumn()


class Reporter:
    """Console plus log file for one command. ``plain=None`` picks rich bars on a terminal."""

    def __init__(self, quiet: bool = False, plain: bool | None = None, stream: Any = None) -> None:
        self.quiet = quiet
        self.stream = stream or sys.stdout
        self._console: Any = None
        self._plain = plain
        self._stream_plain: bool | None = None
        self.rich: Any = None
        self.logger = logging.getLogger("armstone.run")
        self.logger.setLevel(logging.INFO)
        self.logger.propagate = False
        self._file_handler: logging.Handler | None = None

    @property
    def console(self) -> Any:
        """The rich console, made on first use: a warm run to a file or a pipe never imports rich
        (:mod:`armstone.pipeline.plainout`)."""
        if self._console is None:
            from rich.console import Console

            self._console = Console(file=self.stream, highlight=False, soft_wrap=True)
        return self._console

    @property
    def plain(self) -> bool:
        """Plain lines instead of rich bars (not a terminal, unless the caller said)."""
        if self._plain is None:
            self._plain = self._plain_stream or not self.console.is_terminal
        return self._plain

    @property
    def _plain_stream(self) -> bool:
        if self._stream_plain is None:
            self._stream_plain = plain_stream(self.stream)
        return self._stream_plain

    def _print(self, text: str, style: str | None = None) -> None:
        """One line on the console: rich's bars' console while they show, else the stream itself
        when rich would write the line unchanged, else rich's console."""
        if self.rich is not None:
            self.rich.console.print(text, style=style, markup=False)
        elif self._plain_stream and plain_line(text):
            write_line(self.stream, text)
        else:
            self.console.print(text, style=style, markup=False)

    # ---- log file -------------------------------------------------------------------
    def log_to(self, path: Path) -> None:
        path.parent.mkdir(parents=True, exist_ok=True)
        h = _LogFile(path)
        h.setFormatter(logging.Formatter("%(asctime)s %(levelname)s %(name)s: %(message)s"))
        self.logger.addHandler(h)
        self._file_handler = h

    def close_log(self) -> None:
        if self._file_handler is not None:
            self.logger.removeHandler(self._file_handler)
            self._file_handler.close()
            self._file_handler = None

    def stage_logger(self, stage: str) -> logging.Logger:
        """A logger for a running stage: to the run log and to the console."""
        log = logging.getLogger(f"armstone.run.{stage}")
        log.setLevel(logging.INFO)
        log.propagate = True
        for h in [h for h in log.handlers if isinstance(h, _ConsoleHandler)]:
            log.removeHandler(h)
        log.addHandler(_ConsoleHandler(self, stage))
        return log

    # ---- console --------------------------------------------------------------------
    def line(self, text: str) -> None:
        """A plain line on the console (and nothing in the log)."""
        if not self.quiet:
            self._print(text)

    def info(self, text: str) -> None:
        self.logger.info(text)
        self.line(text)

    def warn(self, text: str) -> None:
        self.logger.warning(text)
        self._print(f"warning: {text}", style="yellow")

    def error(self, text: str) -> None:
        self.logger.error(text)
        self._print(text, style="red")

    @contextlib.contextmanager
    def live(self) -> Iterator[None]:
        """Show rich bars for the duration (a no-op when plain or quiet)."""
        if self.quiet or self.plain:
            yield
            return
        from rich.progress import BarColumn, MofNCompleteColumn, Progress as RichProgress, TextColumn, \
            TimeElapsedColumn, TimeRemainingColumn

        self.rich = RichProgress(
            TextColumn("{task.description}"), BarColumn(), MofNCompleteColumn(), TextColumn("{task.fields[unit]}"),
            _RateColumn(), TimeElapsedColumn(), TimeRemainingColumn(), console=self.console, transient=True,
        )
        try:
            with self.rich:
                yield
        finally:
            self.rich = None


class _LogFile(logging.FileHandler):
    """The run's log file; if it cannot be written (a full disk), it stops quietly: the console
    still shows everything, and the error that matters is reported by whatever wrote the store."""

    broken = False

    def emit(self, record: logging.LogRecord) -> None:
        if not self.broken:
            super().emit(record)

    def handleError(self, record: logging.LogRecord) -> None:  # noqa: N802 - logging's name
        self.broken = True


class _ConsoleHandler(logging.Handler):
    def __init__(self, reporter: Reporter, stage: str) -> None:
        super().__init__(logging.INFO)
        self.reporter, self.stage = reporter, stage

    def emit(self, record: logging.LogRecord) -> None:
        msg = f"    [{self.stage}] {record.getMessage()}"
        if record.levelno >= logging.WARNING:
            self.reporter._print(msg, style="yellow")
        else:
            self.reporter.line(msg)
