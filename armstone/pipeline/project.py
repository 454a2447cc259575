"""Where a project's files are found: the user's project first, then the starter project shipped
with armstone (``armstone/project/`` in a wheel, the checkout's root in a source tree)."""

from __future__ import annotations

from functools import cache
from pathlib import Path

#: The folders of a project (``armstone init`` copies them).
PROJECT_FOLDERS = ("pipelines", "configs", "tasks")


@cache
def bundled_project() -> Path | None:
    """The starter project armstone ships, or None when neither place has one (looked up once a
    process: where armstone is installed does not change while it runs)."""
    package = Path(__file__).resolve().parents[1]
    inside = package / "project"
    if (inside / "pipelines").is_dir():
        return inside
    checkout = package.parent
    if (checkout / "pipelines").is_dir() and (checkout / "pyproject.toml").is_file():
        return checkout
    return None


def find_file(ref: str, bases: list[Path]) -> Path | None:
    """The first ``base / ref`` that is a file, over ``bases`` then the bundled project."""
    bundled = bundled_project()
    for base in [*bases, *([bundled] if bundled else [])]:
        cand = base / ref
        if cand.is_file():  # the file the resolved path names: only the one found is resolved
            return cand.resolve()
    return None


def init_project(dest: Path, force: bool = False) -> list[Path]:
    """Copy the starter project's pipelines, configs and tasks into ``dest``; return the files copied.

    Raises
    ------
    FileExistsError
        If a file would be replaced and ``force`` is False (naming the first ones).
    FileNotFoundError
        If armstone ships no starter project (a broken install).
    """
    import shutil

    src = bundled_project()
    if src is None:
        raise FileNotFoundError("this armstone install has no starter project (armstone/project/ is missing)")
    files = [p for name in PROJECT_FOLDERS for p in sorted((src / name).rglob("*"))
             if p.is_file() and "__pycache__" not in p.parts]
    clash = [dest / p.relative_to(src) for p in files if (dest / p.relative_to(src)).exists()]
    if clash and not force:
        shown = ", ".join(str(c) for c in clash[:3]) + (f" and {len(clash) - 3} more" if len(clash) > 3 else "")
        raise FileExistsError(f"{shown} already exist; pass --force to replace them")
    out = []
    for p in files:
        target = dest / p.relative_to(src)
        target.parent.mkdir(parents=True, exist_ok=True)
        shutil.copyfile(p, target)
        out.append(target)
    return out
