"""The one place that imports open3d.

open3d's wheel links libusb-1.0 and fails at import on machines without it. PyPI's
``libusb-package`` ships the library; loading it with ``RTLD_GLOBAL`` first satisfies the link.
"""

from __future__ import annotations

import ctypes
from collections.abc import Iterator
from contextlib import contextmanager
from functools import cache
from types import ModuleType


@cache
def import_open3d() -> ModuleType:
    """Import and return ``open3d``, preloading the libusb shipped by ``libusb-package``."""
    import libusb_package

    lib = libusb_package.get_library_path()
    if lib is not None:
        ctypes.CDLL(str(lib), mode=ctypes.RTLD_GLOBAL)
    import open3d

    return open3d


@contextmanager
def open3d_threads(n: int) -> Iterator[None]:
    """Bound open3d's CPU threads (oneAPI TBB, which no ``OMP_NUM_THREADS`` reaches) to ``n``
    inside the block, and give it back its previous limit after.

    ``open3d.utility.set_max_threads`` acts on the whole process, so nested or concurrent blocks
    in one process share one limit: the stages call it from one thread.
    """
    if n < 1:
        raise ValueError(f"open3d threads must be at least 1, got {n}")
    utility = import_open3d().utility
    before = int(utility.get_max_threads())
    utility.set_max_threads(int(n))
    try:
        yield
    finally:
        utility.set_max_threads(before)
