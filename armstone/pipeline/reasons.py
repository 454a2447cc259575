"""Why a stage must run: compare what it resolves to now with what it resolved to last time."""

from __future__ import annotations

from typing import Any

_MAX_REASONS = 3


def _short(v: Any) -> str:
    text = repr(v)
    return text if len(text) <= 40 else text[:37] + "..."


def config_changes(old: dict[str, Any], new: dict[str, Any]) -> list[str]:
    """'config key a.b changed (1 -> 2)' for every differing key (added and removed too).

    Mappings are compared key by key; anything else (a number, a list, null) is one value, so
    ``[2, 2, 2] -> null`` reads as one change, not as three removed items.
    """
    out: list[str] = []

    def diff(a: Any, b: Any, path: str) -> None:
        if isinstance(a, dict) and isinstance(b, dict):
            for k in sorted(set(a) | set(b), key=str):
                sub = f"{path}.{k}" if path else str(k)
                if k not in a:
                    out.append(f"config key {sub} added ({_short(b[k])})")
                elif k not in b:
                    out.append(f"config key {sub} removed (was {_short(a[k])})")
                else:
                    diff(a[k], b[k], sub)
        elif a != b:
            out.append(f"config key {path} changed ({_short(a)} -> {_short(b)})")

    diff(old, new, "")
    return out


def stale_reasons(record: dict[str, Any] | None, material: dict[str, Any], key: str) -> tuple[str, str]:
    """(status, reason) for a stage whose key is not in the store.

    ``record`` is what this pipeline's stage resolved to at its last successful run; without one
    the stage is ``missing`` and ``new``.
    """
    if record is None:
        return "missing", "new"
    if record.get("key") == key:
        return "missing", "its artifact is no longer in the store"
    reasons: list[str] = []
    if record.get("stage") != material["stage"]:
        reasons.append(f"stage changed ({record.get('stage')} -> {material['stage']})")
    if record.get("version") != material["version"]:
        reasons.append(f"stage version changed ({record.get('version')} -> {material['version']})")
    reasons += config_changes(record.get("config", {}), material["config"])
    old_files, new_files = record.get("files", {}), material["files"]
    for f in sorted(set(old_files) | set(new_files)):
        if old_files.get(f) != new_files.get(f):
            reasons.append(f"file {f} {'changed' if f in old_files and f in new_files else 'added' if f in new_files else 'removed'}")
    old_in, new_in = record.get("inputs", {}), material["inputs"]
    for slot in sorted(set(old_in) | set(new_in)):
        if old_in.get(slot) != new_in.get(slot):
            reasons.append(f"input {slot} changed")
    if record.get("schema") != material["schema"]:
        reasons.append("key schema changed")
    if not reasons:
        reasons.append("key changed")
    more = len(reasons) - _MAX_REASONS
    text = "; ".join(reasons[:_MAX_REASONS]) + (f"; and {more} more" if more > 0 else "")
    return "stale", text
