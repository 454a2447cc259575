"""``artifacts gc``: remove what no pipeline's latest run uses, never what is in use.

Nothing whose key's lock is held (a stage writing it, its checkpoints, its staging) and nothing
named for a live process is touched; each such item comes back as kept, with the reason. A memo
entry (``memo/<stage>/<key>``) goes when no kept artifact's manifest lists it, and none goes while
a running stage holds the memo (:mod:`armstone.pipeline.memo`).
"""

from __future__ import annotations

import contextlib
import fcntl
import json
import os
import shutil
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

from armstone.pipeline.memo import MEMO_LOCK, referenced
from armstone.pipeline.store import Store


@dataclass(frozen=True)
class GcItem:
    """One thing ``gc`` looked at: ``removed`` (or would be, in a dry run) or ``kept``, and why kept."""

    path: str
    removed: bool
    why: str = ""


def pid_alive(pid: int) -> bool:
    """Whether a process with this pid runs on this machine (a zombie does not)."""
    if pid <= 0:
        return False
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    try:  # a zombie is dead: it holds nothing any more
        return Path(f"/proc/{pid}/stat").read_text().split(") ", 1)[1][:1] != "Z"
    except (OSError, IndexError):
        return True


def pid_of(name: str) -> int:
    """The pid in ``<key>.<pid>.<n>`` or ``.<unit>.tmp-<pid>``; -1 if none."""
    if ".tmp-" in name:
        tail = name.rsplit(".tmp-", 1)[1]
        return int(tail) if tail.isdigit() else -1
    parts = name.split(".")
    return int(parts[1]) if len(parts) > 2 and parts[1].isdigit() else -1


def collect(store: Store, keep: set[str], dry_run: bool = False) -> list[GcItem]:
    """Remove artifacts and checkpoints whose keys are not in ``keep``, dead staging, the trash.

    Nothing whose key's lock is held (a stage writing it, its checkpoints, its staging) and
    nothing named for a live process is touched: those come back as kept, with the reason.
    """
    store.writable("be cleaned")
    items: list[GcItem] = []

    def remove(p: Path) -> None:
        if not dry_run:
            if p.parent.name == "artifacts":
                store.discard_dir(p)
            else:
                shutil.rmtree(p, ignore_errors=True) if p.is_dir() else p.unlink(missing_ok=True)

    def under_lock(key: str, paths: list[Path], check_pid: bool) -> None:
        if not paths:
            return
        with store.try_lock(key) as holder:
            for p in paths:
                rel = p.relative_to(store.root).as_posix()
                pid = pid_of(p.name) if check_pid else -1
                if holder is not None:
                    items.append(GcItem(rel, False, f"in use: {holder} holds its lock"))
                elif pid > 0 and pid_alive(pid):
                    items.append(GcItem(rel, False, f"in use: process {pid} is alive"))
                else:
                    remove(p)
                    items.append(GcItem(rel, True))

    by_key: dict[str, list[tuple[Path, bool]]] = {}
    for sub in ("artifacts", "units"):
        for p in store.entries(sub):
            if p.name not in keep:
                by_key.setdefault(p.name, []).append((p, False))
    for p in store.entries("tmp"):
        key = p.name.split(".", 1)[0]
        if pid_of(p.name) < 0 or not key:  # not a staging folder (a probe file of a store open)
            pid = int(p.name.rsplit("-", 1)[-1]) if p.name.rsplit("-", 1)[-1].isdigit() else -1
            if not (pid > 0 and pid_alive(pid)):
                remove(p)
                items.append(GcItem(p.relative_to(store.root).as_posix(), True))
            continue
        by_key.setdefault(key, []).append((p, True))
    for key in sorted(by_key):
        entries = by_key[key]
        under_lock(key, [p for p, _ in entries if p.parent.name != "tmp"], check_pid=False)
        under_lock(key, [p for p, is_tmp in entries if is_tmp], check_pid=True)
    items += _collect_memo(store, keep, remove)
    for p in store.entries("trash"):
        rel = p.relative_to(store.root).as_posix()
        pid = pid_of(p.name)
        if pid > 0 and pid_alive(pid):
            items.append(GcItem(rel, False, f"in use: process {pid} is removing it"))
        else:
            if not dry_run:
                shutil.rmtree(p, ignore_errors=True)
            items.append(GcItem(rel, True))
    if not dry_run:  # the size/mtime stamps of earlier versions are not used any more
        shutil.rmtree(store.root / "stamps", ignore_errors=True)
    return items


def _collect_memo(store: Store, keep: set[str], remove: Callable[[Path], None]) -> list[GcItem]:
    """Memo entries (``memo/<stage>/<key>``) that no kept artifact's manifest lists, and dead staging
    of entries; all kept while a running stage holds the memo's lock."""
    entries = [e for sdir in store.entries("memo") if sdir.is_dir() for e in sorted(sdir.iterdir())]
    if not entries:
        return []
    items: list[GcItem] = []
    fd = os.open(store.root / "locks" / MEMO_LOCK, os.O_RDWR | os.O_CREAT, 0o644)
    try:
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            return [GcItem(e.relative_to(store.root).as_posix(), False, "in use: a running stage holds the memo")
                    for e in entries]
        used: set[tuple[str, str]] = set()
        for key in sorted(keep):
            with contextlib.suppress(OSError, ValueError, AttributeError, TypeError):
                used |= referenced(json.loads((store.artifact_dir(key) / "manifest.json").read_text()))
        for e in entries:
            rel = e.relative_to(store.root).as_posix()
            if e.name.startswith("."):
                pid = pid_of(e.name)
                if pid > 0 and pid_alive(pid):
                    items.append(GcItem(rel, False, f"in use: process {pid} is alive"))
                    continue
            elif (e.parent.name, e.name) in used:
                continue
            remove(e)
            items.append(GcItem(rel, True))
        return items
    finally:
        with contextlib.suppress(OSError):
            fcntl.flock(fd, fcntl.LOCK_UN)
        os.close(fd)
