"""The names and ids of the IK branch classes (:mod:`armstone.robot.branches` classifies
configurations), apart from it so a config naming a class is checked without numpy."""

from __future__ import annotations

BRANCH_NAMES = tuple(f"{s}-{e}" for s in ("front", "back") for e in ("up", "down"))


def branch_id(name: str) -> int:
    """The id of a class name (``"front-up"`` -> 0); ValueError names the valid ones."""
    try:
        return BRANCH_NAMES.index(name)
    except ValueError:
        raise ValueError(f"unknown branch class {name!r}; the classes are {', '.join(BRANCH_NAMES)}") from None
