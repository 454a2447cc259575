"""Units of work shared across a stage's artifacts, by a content key the stage computes.

A checkpoint unit (:class:`~armstone.pipeline.artifact.Units`) belongs to one artifact key: two
configs that differ only in what does not touch a unit (a fault in another layer) still redo it.
A stage that can tell what one unit of its work depends on hashes that into a key and asks
``ctx.memo[key]``: a committed entry of that key, made by any earlier run of the stage, is handed
out ``done`` (its files re-hashed first; a damaged entry is warned about, removed and handed out
to recompute), otherwise an empty entry to write and :meth:`MemoEntry.commit`. The key is the
stage's promise: the engine knows nothing of what it stands for.

Layout: ``memo/<stage>/<key>/`` (files and ``unit.json``, as a unit), staged in
``memo/<stage>/.<key>.<n>.tmp-<pid>``. Every artifact records the entries it used in its manifest
(``memo``: ``key``, ``unit``, ``reused``), and ``artifacts gc`` keeps an entry while a kept
artifact lists it. A running stage holds ``locks/memo.lock`` shared from its first use of the
memo until its artifact is committed; ``gc`` touches no entry while any stage holds it.
"""

from __future__ import annotations

import errno
import fcntl
import itertools
import os
import shutil
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import Any

from armstone.pipeline.artifact import Unit, verify_unit

#: The lock every stage using the memo holds shared, and ``gc`` takes exclusive (under ``locks/``).
MEMO_LOCK = "memo.lock"
_staged = itertools.count()


class MemoEntry(Unit):
    """One memo entry: a :class:`~armstone.pipeline.artifact.Unit` named by its content key.

    ``label`` is what the stage calls it (``"layer1"``): the manifest and the log show it.
    """

    def __init__(self, root: Path, key: str, label: str, fresh: bool = False) -> None:
        super().__init__(root, key)
        self.replaces = fresh and self.done
        if self.replaces:
            self.done, self.meta, self.unreadable = False, {}, None
        if not self.done:  # its own staging folder: two writers of one key in one process do not share one
            self.dir = root / f".{key}.{next(_staged)}.tmp-{os.getpid()}"
        self.key = key
        self.label = label
        self.reused = self.done

    def commit(self, metrics: Mapping[str, float] | None = None, timings: Mapping[str, float] | None = None,
               **meta: Any) -> None:
        """Make the entry durable. If the entry was there already, a forced run's replaces it;
        otherwise (another run committed the same key meanwhile) theirs is kept, since the key says
        both hold the same result, and this one is dropped."""
        if self.replaces and self.final.exists():
            old = self.final.with_name(f".{self.key}.{next(_staged)}.old-{os.getpid()}")
            os.replace(self.final, old)
            shutil.rmtree(old, ignore_errors=True)
        try:
            super().commit(metrics, timings, label=self.label, **meta)
        except OSError as exc:
            if exc.errno not in (errno.ENOTEMPTY, errno.EEXIST) or not (self.final / "unit.json").exists():
                raise
            shutil.rmtree(self.dir, ignore_errors=True)
            theirs = Unit(self.final.parent, self.key)
            self.dir, self.done, self.meta = theirs.dir, True, theirs.meta


class Memo:
    """The memo of one stage (``memo/<stage>/``) as one stage run sees it.

    Parameters
    ----------
    root : Path
        ``memo/<stage>`` in the store.
    lock_path : Path
        ``locks/memo.lock``: held shared from the first entry handed out until :meth:`close`.
    warn : callable
        Where a damaged entry is reported.
    fresh : bool
        Hand out no entry as done and replace those the stage commits (a forced run: ``--force``
        means compute again, e.g. to time it).
    """

    def __init__(self, root: Path, lock_path: Path, warn: Callable[[str], None] | None = None,
                 fresh: bool = False) -> None:
        self.root = root
        self.lock_path = lock_path
        self.warn = warn or (lambda msg: None)
        self.fresh = fresh
        self._fd: int | None = None
        self._handed: dict[str, MemoEntry] = {}

    def _hold(self) -> None:
        if self._fd is None:
            self.root.mkdir(parents=True, exist_ok=True)
            fd = os.open(self.lock_path, os.O_RDWR | os.O_CREAT, 0o644)
            fcntl.flock(fd, fcntl.LOCK_SH)
            self._fd = fd

    def get(self, key: str, label: str = "") -> MemoEntry:
        """The entry of ``key``: ``done`` when a run committed it and its files are intact."""
        if "/" in key or key.startswith(".") or not key:
            raise ValueError(f"memo keys are plain names, got {key!r}")
        if key not in self._handed:
            self._hold()
            entry = MemoEntry(self.root, key, label or key[:12], fresh=self.fresh)
            if entry.done:
                problem = verify_unit(entry)
                if problem is not None:
                    self.warn(f"memo entry {entry.label} ({key[:12]}) is damaged ({problem}); recomputing it")
                    shutil.rmtree(entry.final, ignore_errors=True)
                    entry = MemoEntry(self.root, key, label or key[:12])
            self._handed[key] = entry
        return self._handed[key]

    def __getitem__(self, key: str) -> MemoEntry:
        return self.get(key)

    def refer(self, key: str, label: str = "") -> bool:
        """Record that the artifact uses entry ``key`` without reading it (a resumed unit made from
        it); whether the entry is there."""
        self._hold()
        if key not in self._handed and (self.root / key / "unit.json").exists():
            entry = MemoEntry(self.root, key, label or key[:12])
            self._handed[key] = entry
        return key in self._handed

    def used(self) -> list[dict[str, Any]]:
        """The committed entries this run used, for the manifest: ``key``, ``unit`` (label), ``reused``."""
        return [{"key": e.key, "unit": e.label, "reused": e.reused}
                for e in sorted(self._handed.values(), key=lambda e: (e.label, e.key)) if e.done]

    def abandon(self) -> None:
        """Remove the half-written entries handed out by this object (the stage failed)."""
        for entry in self._handed.values():
            if not entry.done:
                shutil.rmtree(entry.dir, ignore_errors=True)

    def close(self) -> None:
        """Let ``gc`` at the memo again (after the artifact listing the entries is committed)."""
        if self._fd is not None:
            fcntl.flock(self._fd, fcntl.LOCK_UN)
            os.close(self._fd)
            self._fd = None


def referenced(manifest: Mapping[str, Any]) -> set[tuple[str, str]]:
    """``(stage, key)`` of every memo entry an artifact's manifest lists."""
    stage = str(manifest.get("stage", ""))
    out = set()
    for item in manifest.get("memo", []) or []:
        if isinstance(item, Mapping) and isinstance(item.get("key"), str):
            out.add((stage, item["key"]))
    return out
