"""``yaml.safe_dump`` text, through libyaml's emitter when that gives the same text.

The resolved pipeline a run folder keeps (:func:`armstone.pipeline.spec.dump_resolved`) is written
on every run, cached or not; PyYAML's pure-Python emitter took about 6 % of a warm smoke no-op's
instructions for it, libyaml's a quarter of that. The two emitters differ on some strings (where
a long one wraps, a key of 128 characters or more, an empty key, escapes), so libyaml's is used
only for data whose every string is 1 to 100 printable ASCII characters without a space, where
neither emitter wraps or chooses another key style; anything else goes through the pure-Python
emitter as before. ``tests/unit/pipeline/test_yamlout.py`` holds the two texts equal.
"""

from __future__ import annotations

import re
from typing import Any

import yaml

#: Strings libyaml's emitter writes as PyYAML's does (no space: nothing to wrap at; short keys).
_PLAIN = re.compile(r"[!-~]{1,100}\Z")
_CDUMPER = getattr(yaml, "CSafeDumper", None)


def emitted_alike(data: Any) -> bool:
    """Whether both emitters give ``data`` the same text: plain containers of short, spaceless
    ASCII strings, numbers, booleans and None."""
    stack = [data]
    while stack:
        x = stack.pop()
        if isinstance(x, str):
            if not _PLAIN.match(x):
                return False
        elif isinstance(x, dict) and type(x) is dict:
            stack.extend(x.keys())
            stack.extend(x.values())
        elif isinstance(x, list) and type(x) is list:
            stack.extend(x)
        elif not (x is None or type(x) in (bool, int, float)):
            return False
    return True


def safe_dump(data: Any) -> str:
    """``yaml.safe_dump(data, sort_keys=False)``, the same text, faster where libyaml can give it."""
    if _CDUMPER is not None and emitted_alike(data):
        return yaml.dump(data, Dumper=_CDUMPER, sort_keys=False)
    return yaml.safe_dump(data, sort_keys=False)
