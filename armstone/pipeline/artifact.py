"""Handles a stage gets: read an input artifact, write the output, checkpoint units of work.

Stages name files inside their artifact (``"layer0/trace.npz"``); the engine owns every path.
Reading a file of an :class:`Artifact` re-hashes it first (once per handle), so a stage never
computes on bytes that differ from the ones that were written.

Wall-clock figures live apart from results: a file whose name, or one of whose folders, starts
with ``timings`` (``timings.json``, ``layer0/timings.npz``, ``timings/solve.png``) is a timing
sidecar (:func:`is_timing_file`); every other file of an artifact is the same, byte for byte, for
the same key. A checkpoint unit keeps its wall-clock figures in ``Unit.commit(timings=...)``.
"""

from __future__ import annotations

import json
import os
import shutil
import sys
from collections.abc import Callable, Iterator, Mapping
from pathlib import Path, PurePosixPath
from typing import TYPE_CHECKING, Any

from armstone.pipeline.errors import DamagedArtifact, StoreError
from armstone.pipeline.fsutil import check_file, file_record, fsync_tree, write_json_atomic

if TYPE_CHECKING:
    import numpy as np


def is_timing_file(name: str) -> bool:
    """Whether artifact file ``name`` is a wall-clock sidecar rather than a result."""
    return any(part.startswith("timings") for part in PurePosixPath(name).parts)


def _check_name(name: str) -> str:
    """A file name inside an artifact: relative, forward slashes, no ``..``."""
    p = PurePosixPath(name)
    if p.is_absolute() or ".." in p.parts or not p.parts or name != str(p):
        raise ValueError(f"artifact file names are relative paths without '..', got {name!r}")
    if p.parts[0] in ("manifest.json", "unit.json"):
        raise ValueError(f"{name!r} is reserved by the engine")
    return name


def _to_jsonable(obj: Any) -> Any:
    if isinstance(obj, Mapping):
        return {str(k): _to_jsonable(v) for k, v in obj.items()}
    if isinstance(obj, list | tuple):
        return [_to_jsonable(v) for v in obj]
    np = sys.modules.get("numpy")  # no numpy value can exist before numpy is imported (a warm no-op never does)
    if np is not None and isinstance(obj, np.ndarray):
        return obj.tolist()
    if np is not None and isinstance(obj, np.generic):
        return obj.item()
    if isinstance(obj, Path):
        return str(obj)
    return obj


class _Reader:
    """Read files under a directory by artifact-relative name."""

    dir: Path

    def path(self, name: str) -> Path:
        """Path of file ``name``; raises ``FileNotFoundError`` naming the artifact if absent."""
        p = self.dir / _check_name(name)
        if not p.exists():
            raise FileNotFoundError(f"{self!r} has no file {name!r}")
        return p

    def exists(self, name: str) -> bool:
        return (self.dir / _check_name(name)).exists()

    def load_npz(self, name: str) -> dict[str, np.ndarray]:
        """All arrays of an ``.npz`` file, loaded eagerly (no pickles)."""
        import numpy as np

        with np.load(self.path(name), allow_pickle=False) as data:
            return {k: data[k] for k in data.files}

    def load_json(self, name: str) -> Any:
        return json.loads(self.path(name).read_text())

    def read_text(self, name: str) -> str:
        return self.path(name).read_text()


class _Writer:
    """Write files under a directory by artifact-relative name."""

    dir: Path

    def path(self, name: str) -> Path:
        """A path to write file ``name`` to (parent folders are made)."""
        p = self.dir / _check_name(name)
        p.parent.mkdir(parents=True, exist_ok=True)
        return p

    def save_npz(self, name: str, compress: bool = False, **arrays: np.ndarray) -> Path:
        """Write arrays as ``.npz``; ``compress`` trades write time for size."""
        import numpy as np

        p = self.path(name)
        with p.open("wb") as f:
            (np.savez_compressed if compress else np.savez)(f, **arrays)
        return p

    def save_json(self, name: str, obj: Any) -> Path:
        p = self.path(name)
        p.write_text(json.dumps(_to_jsonable(obj), indent=2, sort_keys=True) + "\n")
        return p

    def save_text(self, name: str, text: str) -> Path:
        p = self.path(name)
        p.write_text(text)
        return p

    def save_bytes(self, name: str, data: bytes) -> Path:
        p = self.path(name)
        p.write_bytes(data)
        return p

    def copy_in(self, name: str, src: str | Path) -> Path:
        """Copy an existing file into the artifact under ``name``."""
        p = self.path(name)
        shutil.copyfile(src, p)
        return p


class Artifact(_Reader):
    """A finished, verified artifact: read-only.

    Attributes
    ----------
    key : str
        Content address (sha256 hex of stage, version, config and input keys).
    stage : str
        The registered stage that made it (``"slice"``).
    config : dict
        The resolved config it was made with.
    inputs : dict
        Input name -> key (or list of keys).
    metrics : dict
        The scalar metrics the stage returned, and its wall-clock timings.
    timings : dict
        The wall-clock figures among ``metrics`` (they differ from run to run).
    """

    def __init__(self, directory: Path, manifest: dict[str, Any]) -> None:
        self.dir = directory
        self.manifest = manifest
        self.key: str = manifest["key"]
        self.stage: str = manifest["stage"]
        self.config: dict[str, Any] = manifest["config"]
        self.inputs: dict[str, Any] = manifest["inputs"]
        self.metrics: dict[str, float] = manifest.get("metrics", {})
        self.timings: dict[str, float] = manifest.get("timings", {})
        self._checked: set[str] = set()

    def files(self) -> list[str]:
        return sorted(self.manifest["files"])

    def path(self, name: str) -> Path:
        """Path of file (or folder) ``name``, re-hashed against the manifest on first use.

        Raises
        ------
        FileNotFoundError
            If the artifact has no such file.
        DamagedArtifact
            If the file (or a file under the folder) is not the one that was written.
        """
        p = _Reader.path(self, name)
        if name not in self._checked:
            files = self.manifest["files"]
            names = [name] if p.is_file() else [f for f in files if f.startswith(name.rstrip("/") + "/")]
            if p.is_file() and name not in files:
                raise DamagedArtifact(self.key, f"{name} is not in the manifest")
            for f in names:
                if f in self._checked:
                    continue
                problem = check_file(self.dir / f, files[f], shown=f)
                if problem is not None:
                    raise DamagedArtifact(self.key, problem)
                self._checked.add(f)
            self._checked.add(name)
        return p

    def checked_dir(self) -> Path:
        """The artifact's folder, every file of it re-hashed against the manifest first: for the
        domain classes that read their own files from a folder (``PrintTask.load_dir``).

        Raises
        ------
        DamagedArtifact
            If a file is missing or is not the one that was written.
        """
        for name in self.files():
            try:
                self.path(name)
            except FileNotFoundError as exc:
                raise DamagedArtifact(self.key, f"{name} is missing") from exc
        return self.dir

    def __repr__(self) -> str:
        return f"Artifact({self.stage}:{self.key[:12]})"


class ArtifactWriter(_Writer):
    """Writes the output artifact into a staging directory that the engine commits atomically."""

    def __init__(self, staging: Path) -> None:
        self.dir = staging

    def __repr__(self) -> str:
        return f"ArtifactWriter({self.dir})"


class Unit(_Reader, _Writer):
    """One checkpointed unit of a long stage (a layer). Write, then :meth:`commit`.

    A committed unit survives a crash; a resumed stage sees ``done`` and reads it back. Its files
    become ``<unit>/<file>`` in the final artifact. ``unreadable`` says why a ``unit.json`` that
    exists cannot be read (the unit then counts as damaged).
    """

    def __init__(self, root: Path, name: str) -> None:
        self.name = name
        self.final = root / name
        self.done = (self.final / "unit.json").exists()
        self.unreadable: str | None = None
        if self.done:
            self.dir = self.final
            try:
                self.meta: dict[str, Any] = json.loads((self.final / "unit.json").read_text())
                if not isinstance(self.meta, dict) or not isinstance(self.meta.get("files"), dict):
                    raise ValueError("not a unit record")
            except (OSError, ValueError) as exc:
                self.meta, self.unreadable = {}, f"{self.final / 'unit.json'} is unreadable ({exc})"
        else:
            self.dir = root / f".{name}.tmp-{os.getpid()}"
            if self.dir.exists():
                shutil.rmtree(self.dir)
            self.meta = {}

    @property
    def metrics(self) -> dict[str, float]:
        return dict(self.meta.get("metrics", {}))

    def path(self, name: str) -> Path:
        if self.done:
            return _Reader.path(self, name)
        return _Writer.path(self, name)

    @property
    def timings(self) -> dict[str, float]:
        """The wall-clock figures committed with the unit (kept when a later run reuses it)."""
        return dict(self.meta.get("timings", {}))

    def commit(self, metrics: Mapping[str, float] | None = None, timings: Mapping[str, float] | None = None,
               **meta: Any) -> None:
        """Make the unit durable: checksums, fsync, rename into place.

        ``metrics`` are results (the same for the same inputs); ``timings`` are wall-clock
        figures, kept with the checkpoint only (its ``unit.json`` is not part of the artifact).
        """
        if self.done:
            raise StoreError(f"unit {self.name!r} is already committed")
        self.dir.mkdir(parents=True, exist_ok=True)
        files = {
            str(p.relative_to(self.dir).as_posix()): file_record(p)
            for p in sorted(self.dir.rglob("*"))
            if p.is_file()
        }
        body = {"unit": self.name, "files": files, "metrics": dict(metrics or {}),
                "timings": {str(k): float(v) for k, v in (timings or {}).items()}, **_to_jsonable(meta)}
        write_json_atomic(self.dir / "unit.json", body)
        fsync_tree(self.dir)
        os.replace(self.dir, self.final)
        fsync_tree(self.final.parent, files=False)
        self.dir, self.done, self.meta = self.final, True, body


def verify_unit(unit: Unit) -> str | None:
    """Why a committed unit's files are not the ones it recorded, or None."""
    if unit.unreadable:
        return unit.unreadable
    for name, meta in unit.meta.get("files", {}).items():
        problem = check_file(unit.final / name, meta)
        if problem is not None:
            return problem
    return None


class Units:
    """Checkpoints of one stage run, keyed by unit name; lives in the store beside the artifact.

    A committed unit whose files fail their checksums is warned about, removed, and handed out
    as not done, so the stage recomputes it.
    """

    def __init__(self, root: Path, warn: Callable[[str], None] | None = None) -> None:
        self.root = root
        self.root.mkdir(parents=True, exist_ok=True)
        self.warn = warn or (lambda msg: None)
        self._handed: dict[str, Unit] = {}

    def __getitem__(self, name: str) -> Unit:
        if "/" in name or name.startswith(".") or not name:
            raise ValueError(f"unit names are plain names, got {name!r}")
        if name not in self._handed:
            unit = Unit(self.root, name)
            if unit.done:
                problem = verify_unit(unit)
                if problem is not None:
                    self.warn(f"checkpoint {name!r} is damaged ({problem}); recomputing it")
                    shutil.rmtree(unit.final, ignore_errors=True)
                    unit = Unit(self.root, name)
            self._handed[name] = unit
        return self._handed[name]

    def abandon(self) -> None:
        """Remove the half-written units handed out by this object (the stage failed)."""
        for unit in self._handed.values():
            if not unit.done:
                shutil.rmtree(unit.dir, ignore_errors=True)

    def committed(self) -> Iterator[Unit]:
        """Every unit committed so far (this run or an earlier, interrupted one)."""
        for p in sorted(self.root.iterdir()):
            if p.is_dir() and not p.name.startswith(".") and (p / "unit.json").exists():
                yield self[p.name]
