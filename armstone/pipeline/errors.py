"""Exceptions of the pipeline engine; ``armstone.cli`` maps them to exit codes."""

from __future__ import annotations

from armstone.errors import ArmstoneError, InputError


class ConfigError(ArmstoneError):
    """One or more located problems in pipeline or config files (exit code 2).

    Each problem is an :class:`~armstone.errors.InputError`, printed as ``FILE:LINE: key: message``.
    """

    def __init__(self, problems: list[InputError]) -> None:
        self.problems = problems
        super().__init__("\n".join(p.located() for p in problems))

    def __reduce__(self):
        return (ConfigError, (self.problems,))


class StoreError(ArmstoneError):
    """The artifact store is unusable (not a directory, no permission, a full disk), or was asked
    for something it does not hold (exit code 2)."""


class DamagedArtifact(StoreError):
    """A file of an artifact is not the one that was written (found when a stage read it).

    The runner removes the artifact and, when its stage is part of the run, recomputes it.
    """

    def __init__(self, key: str, problem: str) -> None:
        self.key = key
        self.problem = problem
        super().__init__(f"artifact {key[:12]} is damaged: {problem}")

    def __reduce__(self):
        return (DamagedArtifact, (self.key, self.problem))


class StageFailed(ArmstoneError):
    """A stage raised while running (exit code 1). The store keeps every finished unit."""

    def __init__(self, stage: str, cause: BaseException) -> None:
        self.stage = stage
        self.cause = cause
        super().__init__(f"stage {stage!r} failed: {type(cause).__name__}: {cause}")

    def __reduce__(self):
        try:
            import pickle

            pickle.dumps(self.cause)
            cause: BaseException = self.cause
        except Exception:  # an unpicklable cause travels as its text
            cause = RuntimeError(f"{type(self.cause).__name__}: {self.cause}")
        return (StageFailed, (self.stage, cause))


class MetricRegression(ArmstoneError):
    """A metric is worse than its baseline allows (exit code 3)."""
