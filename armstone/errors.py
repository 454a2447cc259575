"""The one exception root of armstone, shared by the engine and the domain packages.

Domain code raises :class:`InputError` for bad user input (a malformed G-code line, a mesh that is
not watertight, an unreachable task). The engine maps it to exit code 2 and prints it as
``FILE:LINE: what is wrong`` without writing anything to the store.
"""

from __future__ import annotations

from pathlib import Path


class ArmstoneError(Exception):
    """Root of every error armstone raises on purpose."""


class InputError(ArmstoneError):
    """Bad user input, located in a file when a file is to blame.

    Parameters
    ----------
    message : str
        What is wrong and what to change.
    file : str or Path, optional
        The file at fault.
    line : int, optional
        1-based line in ``file``.
    key : str, optional
        Dotted key path inside a config, when a key is to blame.
    """

    def __init__(
        self,
        message: str,
        *,
        file: str | Path | None = None,
        line: int | None = None,
        key: str | None = None,
    ) -> None:
        self.message = message
        self.file = None if file is None else str(file)
        self.line = line
        self.key = key
        super().__init__(self.located())

    def __reduce__(self):  # picklable across process pools and Ray
        return (_rebuild_input_error, (self.message, self.file, self.line, self.key))

    def located(self) -> str:
        """``FILE:LINE: key: message``, leaving out the parts that are unknown."""
        head = ""
        if self.file is not None:
            head = self.file if self.line is None else f"{self.file}:{self.line}"
            head += ": "
        if self.key:
            head += f"{self.key}: "
        return head + self.message


def _rebuild_input_error(message: str, file: str | None, line: int | None, key: str | None) -> InputError:
    return InputError(message, file=file, line=line, key=key)


class ArtifactContentError(ArmstoneError):
    """A file of an artifact lacks what its class reads: another version wrote it, or none did.

    Parameters
    ----------
    what : str
        The artifact, in words (``"the evaluation of layer 1"``).
    path : Path
        The file.
    key : str or None
        The missing key; None when the whole file is missing.
    present : list of str
        The keys the file has.
    """

    def __init__(self, what: str, path: Path, key: str | None, present: list[str]) -> None:
        self.what, self.path, self.key, self.present = what, str(path), key, list(present)
        if key is None:
            text = f"{what}: {path} is missing; rerun the stage that makes it"
        else:
            text = (f"{what}: {path} has no {key!r} (it has {', '.join(present) or 'nothing'}); it was written "
                    "by another version of armstone: rerun the stage that makes it")
        super().__init__(text)

    def __reduce__(self):  # picklable across process pools and Ray
        return (ArtifactContentError, (self.what, Path(self.path), self.key, self.present))
