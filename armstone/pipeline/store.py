"""The content-addressed artifact store.

Layout under the store root (``.armstone/`` by default)::

    artifacts/<key>/manifest.json + data files    finished artifacts, never modified in place
    units/<key>/<unit>/                           checkpoints of a stage still running or killed
    memo/<stage>/<unit key>/                      units shared across a stage's artifacts (armstone.pipeline.memo)
    tmp/<key>.<pid>.<n>/                          staging of an artifact being written
    locks/<key>.lock                              one flock per key: one writer at a time
    pipelines/<pipeline>/<stage>.json             what each pipeline stage last resolved to
    trash/                                        corrupt or replaced artifacts on their way out

An artifact appears by one ``rename`` of a fully written, fsynced staging directory; anything
else in the store is never trusted as an artifact. Every use of an artifact re-hashes its files
(no size/mtime shortcut): the whole artifact when the cache decides it is usable, and each file
again when a stage reads it (:class:`~armstone.pipeline.artifact.Artifact`).

Staging (``tmp/<key>.*``, ``units/<key>/.<unit>.tmp-*``) is only ever written under the key's
lock, so whoever holds the lock may remove what an earlier, failed writer left behind, and
``gc`` leaves alone anything whose lock is held.

A store that cannot be written (a read-only mount, no permission, a full disk) still serves
everything that only reads; what would write says so with a :class:`StoreError`.
"""

from __future__ import annotations

import contextlib
import fcntl
import itertools
import json
import os
import shutil
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from armstone import __version__
from armstone.pipeline.artifact import Artifact, ArtifactWriter, Units
from armstone.pipeline.errors import StoreError
from armstone.pipeline.memo import MEMO_LOCK, Memo
from armstone.pipeline.fsutil import (
    NO_SPACE,
    NO_WRITE,
    check_file,
    describe_os_error,
    file_record,
    fsync_tree,
    write_json_atomic,
)

#: 2: xxh3-128 file hashes, checkpoint units folded in without their unit.json. 1 is still read.
MANIFEST_SCHEMA = 2
_READABLE_SCHEMAS = (1, 2)
_SUBDIRS = ("artifacts", "units", "memo", "tmp", "locks", "pipelines", "trash")
_counter = itertools.count()


def default_store_root(cwd: Path | None = None) -> Path:
    """``$ARMSTONE_STORE`` or ``.armstone/`` under the working directory."""
    env = os.environ.get("ARMSTONE_STORE")
    return Path(env) if env else (cwd or Path.cwd()) / ".armstone"


@contextlib.contextmanager
def _os_errors(doing: str) -> Iterator[None]:
    """Turn an OSError into a :class:`StoreError` that says what was being done and what to do."""
    try:
        yield
    except StoreError:
        raise
    except OSError as exc:
        raise StoreError(describe_os_error(exc, doing)) from exc


@dataclass
class Staging:
    """An artifact being written: a writer into ``tmp/`` that :meth:`Store.commit` turns final."""

    key: str
    dir: Path
    writer: ArtifactWriter

    def abort(self) -> None:
        shutil.rmtree(self.dir, ignore_errors=True)


class Store:
    """Artifacts by key, with atomic commits, verification and per-key locks.

    Raises
    ------
    StoreError
        If ``root`` is not a directory, or cannot be created or read.
    """

    def __init__(self, root: Path, warn: Callable[[str], None] | None = None) -> None:
        self.root = Path(root)
        self.warn = warn or (lambda msg: None)
        self.read_only = False
        self.read_only_why = ""
        self._open()

    def _open(self) -> None:
        root = self.root
        if root.exists() and not root.is_dir():
            raise StoreError(f"the artifact store {root} is not a directory: point --store or ARMSTONE_STORE "
                             "at a directory, or at a path that does not exist yet")
        try:
            for sub in _SUBDIRS:
                (root / sub).mkdir(parents=True, exist_ok=True)
            probe = root / "tmp" / f".probe-{os.getpid()}"
            os.close(os.open(probe, os.O_WRONLY | os.O_CREAT | os.O_TRUNC, 0o644))
            probe.unlink()
        except OSError as exc:
            if exc.errno in NO_WRITE | NO_SPACE and root.is_dir() and os.access(root, os.R_OK | os.X_OK):
                self.read_only, self.read_only_why = True, str(exc.strerror)
                self.warn(f"the artifact store {root} cannot be written ({exc.strerror}), so it is used read-only: "
                          "cached artifacts are used, nothing is recorded, and a stage that has to run stops")
                return
            raise StoreError(describe_os_error(exc, f"opening the artifact store {root}")) from exc

    def writable(self, doing: str) -> None:
        """Raise a StoreError saying the store cannot ``doing`` if it is read-only."""
        if self.read_only:
            raise StoreError(f"the artifact store {self.root} is read-only ({self.read_only_why}), so it cannot "
                             f"{doing}; use a writable store with --store or ARMSTONE_STORE")

    def entries(self, sub: str) -> list[Path]:
        """The entries of a store folder (``artifacts``, ``tmp``...), sorted; none if it is absent."""
        try:
            return sorted((self.root / sub).iterdir())
        except FileNotFoundError:
            return []

    # ---- reading -------------------------------------------------------------------------
    def artifact_dir(self, key: str) -> Path:
        return self.root / "artifacts" / key

    def has(self, key: str) -> bool:
        """Whether a committed artifact directory exists (not verified)."""
        return (self.artifact_dir(key) / "manifest.json").is_file()

    def manifest(self, key: str) -> dict[str, Any]:
        with _os_errors(f"reading the manifest of artifact {key[:12]}"):
            return json.loads((self.artifact_dir(key) / "manifest.json").read_text())

    def check(self, key: str, every: bool = False) -> list[str]:
        """What is wrong with artifact ``key`` (empty: nothing). Re-hashes every file.

        Each problem names a file relative to the artifact's folder (:meth:`artifact_dir`). Stops
        at the first problem unless ``every``. A file that the manifest does not list is a problem
        too: nothing unrecorded is trusted.
        """
        d = self.artifact_dir(key)
        try:
            man = json.loads((d / "manifest.json").read_text())
        except (OSError, json.JSONDecodeError):
            return ["manifest.json is missing or unreadable"]
        if not isinstance(man, dict) or man.get("key") != key or man.get("schema") not in _READABLE_SCHEMAS:
            return ["manifest.json does not describe this key"]
        problems: list[str] = []
        files = man.get("files", {})
        for name, record in sorted(files.items()):
            problem = check_file(d / name, record, shown=name)
            if problem is not None:
                problems.append(problem)
                if not every:
                    return problems
        for p in sorted(d.rglob("*")):
            rel = p.relative_to(d).as_posix()
            if p.is_file() and rel != "manifest.json" and rel not in files:
                problems.append(f"{rel} is not in the manifest")
                if not every:
                    return problems
        return problems

    def check_units(self) -> list[tuple[str, str]]:
        """``(units/<key>/<unit>, problem)`` for every committed checkpoint whose files are damaged."""
        from armstone.pipeline.artifact import Unit, verify_unit

        out = []
        for kdir in self.entries("units"):
            if not kdir.is_dir():
                continue
            for udir in sorted(kdir.iterdir()):
                if udir.is_dir() and not udir.name.startswith(".") and (udir / "unit.json").exists():
                    problem = verify_unit(Unit(kdir, udir.name))
                    if problem is not None:
                        out.append((udir.relative_to(self.root).as_posix(), problem))
        return out

    def check_memo(self) -> list[tuple[str, str]]:
        """``(memo/<stage>/<key>, problem)`` for every committed memo entry whose files are damaged."""
        from armstone.pipeline.artifact import Unit, verify_unit

        out = []
        for sdir in self.entries("memo"):
            for edir in sorted(sdir.iterdir()) if sdir.is_dir() else []:
                if edir.is_dir() and not edir.name.startswith(".") and (edir / "unit.json").exists():
                    problem = verify_unit(Unit(sdir, edir.name))
                    if problem is not None:
                        out.append((edir.relative_to(self.root).as_posix(), problem))
        return out

    def memo_sizes(self) -> dict[str, tuple[int, int]]:
        """Per stage, how many memo entries the store holds and their bytes (not verified)."""
        out = {}
        for sdir in self.entries("memo"):
            entries = [e for e in sorted(sdir.iterdir()) if e.is_dir() and not e.name.startswith(".")] \
                if sdir.is_dir() else []
            if entries:
                out[sdir.name] = (len(entries), sum(p.stat().st_size for e in entries for p in e.rglob("*")
                                                    if p.is_file()))
        return out

    def stage_of(self, key: str) -> str:
        """The stage that made ``key``, or ``"?"`` if its manifest cannot be read."""
        try:
            return str(self.manifest(key).get("stage", "?"))
        except (StoreError, ValueError, AttributeError):
            return "?"

    def open(self, key: str) -> Artifact:
        """The artifact for ``key`` without verifying it now (its files are still checked when read)."""
        return Artifact(self.artifact_dir(key), self.manifest(key))

    def lookup(self, key: str) -> Artifact | None:
        """The verified artifact for ``key``; a damaged one is moved out, warned about, and None."""
        d = self.artifact_dir(key)
        if not d.is_dir():
            return None
        problems = self.check(key)
        if problems:
            self.warn(f"artifact {key[:12]} is damaged ({problems[0]}); it will be recomputed")
            self.discard(key)
            return None
        return Artifact(d, self.manifest(key))

    def discard(self, key: str) -> None:
        """Move a (damaged or replaced) artifact out of the way; a read-only store keeps it, warning."""
        if self.read_only:
            self.warn(f"artifact {key[:12]} stays in place: the store is read-only")
            return
        self.discard_dir(self.artifact_dir(key))

    def discard_dir(self, d: Path) -> None:
        """Move a folder of the store to the trash, then delete it."""
        dest = self.root / "trash" / f"{d.name}.{os.getpid()}.{next(_counter)}"
        with contextlib.suppress(FileNotFoundError):
            os.rename(d, dest)
            shutil.rmtree(dest, ignore_errors=True)

    def keys(self) -> list[str]:
        return [p.name for p in self.entries("artifacts") if (p / "manifest.json").is_file()]

    def resolve_prefix(self, prefix: str) -> str:
        """The one key starting with ``prefix``."""
        hits = [k for k in self.keys() if k.startswith(prefix)]
        if len(hits) != 1:
            raise StoreError(f"{'no' if not hits else len(hits)} artifacts in {self.root} match {prefix!r}")
        return hits[0]

    # ---- writing -------------------------------------------------------------------------
    @contextlib.contextmanager
    def lock(self, key: str, on_wait: Callable[[str], None] | None = None) -> Iterator[None]:
        """Hold the key's lock; if another process holds it, say so through ``on_wait`` and wait."""
        self.writable(f"lock {key[:12]}")
        path = self.root / "locks" / f"{key}.lock"
        with _os_errors(f"taking the lock {path}"):
            fd = os.open(path, os.O_RDWR | os.O_CREAT, 0o644)
        try:
            try:
                fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except BlockingIOError:
                holder = os.pread(fd, 64, 0).decode(errors="replace").strip() or "?"
                if on_wait:
                    on_wait(holder)
                fcntl.flock(fd, fcntl.LOCK_EX)
            with contextlib.suppress(OSError):  # who holds it is a courtesy: a full disk must not stop the run
                os.ftruncate(fd, 0)
                os.pwrite(fd, f"pid {os.getpid()}".encode(), 0)
            yield
        finally:
            with contextlib.suppress(OSError):
                os.ftruncate(fd, 0)
            fcntl.flock(fd, fcntl.LOCK_UN)
            os.close(fd)

    @contextlib.contextmanager
    def try_lock(self, key: str) -> Iterator[str | None]:
        """Take the key's lock if free, yielding None; if another process holds it, yield who does."""
        path = self.root / "locks" / f"{key}.lock"
        with _os_errors(f"taking the lock {path}"):
            fd = os.open(path, os.O_RDWR | os.O_CREAT, 0o644)
        try:
            try:
                fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except BlockingIOError:
                yield os.pread(fd, 64, 0).decode(errors="replace").strip() or "another process"
                return
            try:
                yield None
            finally:
                fcntl.flock(fd, fcntl.LOCK_UN)
        finally:
            os.close(fd)

    def clean_staging(self, key: str) -> list[str]:
        """Remove what failed writers of ``key`` left (staging dirs, half-written units), after
        putting back the finished units a writer killed mid-commit had folded in.

        Call it holding the key's lock: every writer of ``key`` holds it, so nothing removed here
        is in use. Returns the store-relative paths removed.
        """
        units = self.root / "units" / key
        for hold in [p for p in self.entries("tmp") if p.name.startswith(f"{key}.") and p.name.endswith(".units")]:
            back = self._units_back(hold.with_name(hold.name.removesuffix(".units")), hold, units)
            if back:
                self.warn(f"put back checkpoint(s) {', '.join(back)} of {key[:12]} that a killed commit had taken")
        gone = [p for p in self.entries("tmp") if p.name.startswith(f"{key}.")]
        if units.is_dir():
            gone += [p for p in sorted(units.iterdir()) if p.name.startswith(".") and ".tmp-" in p.name]
        for p in gone:
            shutil.rmtree(p, ignore_errors=True) if p.is_dir() else p.unlink(missing_ok=True)
        return [p.relative_to(self.root).as_posix() for p in gone]

    def units(self, key: str) -> Units:
        """Checkpoint units of the stage run that will produce ``key``."""
        self.writable(f"checkpoint {key[:12]}")
        with _os_errors(f"making the checkpoint folder of {key[:12]}"):
            return Units(self.root / "units" / key, warn=self.warn)

    def memo(self, stage: str, fresh: bool = False) -> Memo:
        """The memo of stage kind ``stage``, shared by all its artifacts (:mod:`armstone.pipeline.memo`);
        ``fresh``: a forced run, which reuses no entry and replaces those it makes."""
        self.writable(f"keep the memo of {stage}")
        return Memo(self.root / "memo" / stage, self.root / "locks" / MEMO_LOCK, warn=self.warn, fresh=fresh)

    def clear_units(self, key: str) -> None:
        shutil.rmtree(self.root / "units" / key, ignore_errors=True)

    def begin(self, key: str) -> Staging:
        self.writable(f"write {key[:12]}")
        d = self.root / "tmp" / f"{key}.{os.getpid()}.{next(_counter)}"
        with _os_errors(f"making the staging folder {d}"):
            d.mkdir(parents=True)
        return Staging(key, d, ArtifactWriter(d))

    def commit(self, staging: Staging, units: Units | None, fields: dict[str, Any]) -> Artifact:
        """Fold committed units in, checksum, write the manifest, fsync, rename into place.

        A unit's files become ``<unit>/...`` of the artifact; its ``unit.json`` (the checkpoint's
        own record, with its wall-clock timings) waits in ``tmp/<staging>.units/`` until the
        artifact is in place. On failure (a full disk) the staging folder is removed and the
        units are renamed back (no byte needs writing), so a later run resumes from them; if
        the process dies instead, :meth:`clean_staging` puts them back.
        """
        d = staging.dir
        hold = d.with_name(d.name + ".units")
        try:
            with _os_errors(f"writing artifact {staging.key[:12]} into {d}"):
                if units is not None:
                    hold.mkdir()
                    for unit in list(units.committed()):
                        target = d / unit.name
                        if target.exists():
                            raise StoreError(f"the stage wrote {unit.name!r} and also committed a unit of that name")
                        os.rename(unit.dir, target)
                        os.rename(target / "unit.json", hold / f"{unit.name}.json")
                files = {
                    p.relative_to(d).as_posix(): file_record(p)
                    for p in sorted(d.rglob("*"))
                    if p.is_file()
                }
                manifest = {
                    "schema": MANIFEST_SCHEMA,
                    "key": staging.key,
                    "armstone_version": __version__,
                    **fields,
                    "files": files,
                }
                write_json_atomic(d / "manifest.json", manifest)
                fsync_tree(d)
                final = self.artifact_dir(staging.key)
                if final.exists():
                    self.discard_dir(final)
                os.rename(d, final)
                fsync_tree(final.parent, files=False)
        except BaseException:
            if units is not None:
                self._units_back(d, hold, units.root)
            staging.abort()
            raise
        if units is not None:
            shutil.rmtree(hold, ignore_errors=True)
            shutil.rmtree(units.root, ignore_errors=True)
        return Artifact(final, manifest)

    @staticmethod
    def _units_back(staging_dir: Path, hold: Path, units_root: Path) -> list[str]:
        """Rename the units folded into a staging dir that never became final back into place."""
        back = []
        for record in sorted(hold.glob("*.json")) if hold.is_dir() else []:
            name = record.stem
            with contextlib.suppress(OSError):
                if (staging_dir / name).is_dir() and not (units_root / name).exists():
                    units_root.mkdir(parents=True, exist_ok=True)
                    os.rename(staging_dir / name, units_root / name)
                    os.rename(record, units_root / name / "unit.json")
                    back.append(name)
        shutil.rmtree(hold, ignore_errors=True)
        return back

    # ---- pipeline records ----------------------------------------------------------------
    def record_get(self, pipeline: str, stage: str) -> dict[str, Any] | None:
        try:
            return json.loads((self.root / "pipelines" / pipeline / f"{stage}.json").read_text())
        except (OSError, json.JSONDecodeError):
            return None

    def record_put(self, pipeline: str, stage: str, record: dict[str, Any]) -> None:
        """Remember what a pipeline's stage resolved to (skipped in a read-only store)."""
        if self.read_only:
            return
        with _os_errors(f"recording stage {stage!r} of pipeline {pipeline!r}"):
            write_json_atomic(self.root / "pipelines" / pipeline / f"{stage}.json", record)

    def recorded_keys(self) -> set[str]:
        out: set[str] = set()
        for p in (self.root / "pipelines").glob("*/*.json"):
            with contextlib.suppress(OSError, json.JSONDecodeError, KeyError, TypeError):
                out.add(json.loads(p.read_text())["key"])
        return out

    def size_bytes(self, key: str) -> int:
        return sum(p.stat().st_size for p in self.artifact_dir(key).rglob("*") if p.is_file())

