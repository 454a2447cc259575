"""How the domain classes lay out their files in an artifact's folder, and read them back strictly.

Each class that crosses a stage boundary names its own file (``BaseReference.FILE`` is
``reference.npz``) and, when it is per layer, keeps it under :func:`layer_dir`; stages only hand
over folders. Reading goes through :func:`open_npz`, whose missing keys raise
:class:`armstone.errors.ArtifactContentError` naming the artifact, the file and the key, never a
``KeyError`` or a silent default.
"""

from __future__ import annotations

import json
from collections.abc import Iterator, Mapping
from pathlib import Path
from typing import Any

import numpy as np

from armstone.errors import ArtifactContentError


def layer_dir(layer: int) -> str:
    """The folder of layer ``layer``'s files inside an artifact (the stages' checkpoint unit)."""
    return f"layer{int(layer)}"


def layer_file(directory: str | Path, layer: int, name: str) -> Path:
    """``directory / layer<L> / name``."""
    return Path(directory) / layer_dir(layer) / name


def layers_in(directory: str | Path, name: str) -> list[int]:
    """The layers whose ``layer<L>/name`` exists under ``directory``, ascending."""
    out = []
    for p in Path(directory).glob(f"layer*/{name}"):
        head = p.parent.name
        if head[5:].isdigit() and p.is_file():
            out.append(int(head[5:]))
    return sorted(out)


class NpzContent(Mapping[str, np.ndarray]):
    """The arrays of one ``.npz`` file of an artifact; a missing key names the artifact."""

    def __init__(self, arrays: dict[str, np.ndarray], path: Path, what: str) -> None:
        self._arrays, self.path, self.what = arrays, path, what

    def __getitem__(self, key: str) -> np.ndarray:
        try:
            return self._arrays[key]
        except KeyError:
            raise ArtifactContentError(self.what, self.path, key, sorted(self._arrays)) from None

    def __iter__(self) -> Iterator[str]:
        return iter(self._arrays)

    def __len__(self) -> int:
        return len(self._arrays)

    @property
    def files(self) -> list[str]:
        """The keys, as ``numpy.lib.npyio.NpzFile.files``."""
        return list(self._arrays)

    def __enter__(self) -> NpzContent:
        return self

    def __exit__(self, *exc: object) -> None:
        return None

    def text(self, key: str) -> str:
        """A 0-d string array as ``str``."""
        return str(self[key])

    def json(self, key: str) -> Any:
        """A 0-d string array holding JSON, parsed."""
        return json.loads(str(self[key]))


def open_npz(path: str | Path, what: str) -> NpzContent:
    """Every array of ``path`` (no pickles), loaded eagerly and C-ordered (a file of
    :func:`save_npz_lzma` or :func:`save_npz_deflate` stores tables column by column); ``what``
    names the artifact (``"the base reference"``) in the error a missing key raises. Usable in a ``with`` block, as
    ``numpy.load``; a missing file raises ``FileNotFoundError`` as numpy does."""
    path = Path(path)
    with np.load(path, allow_pickle=False) as data:
        arrays = {k: _c_order(data[k]) for k in data.files}
    return NpzContent(arrays, path, what)


def _c_order(a: np.ndarray) -> np.ndarray:
    return a if a.flags.c_contiguous else np.ascontiguousarray(a)


def save_npz_lzma(file: Any, arrays: Mapping[str, Any]) -> None:
    """Write ``arrays`` as an ``.npz`` whose members are LZMA-compressed, tables column by column.

    A plain ``.npz``: ``numpy.load`` reads it (Python's :mod:`zipfile` decompresses LZMA members)
    and gives back equal arrays; a 2-D or larger array is stored in Fortran order (the ``.npy``
    header says so), so each column's smooth samples sit together. Small and slow: a bowtie layer's
    bead (173,103 float64 positions) is 2.11 MB against 3.31 MB deflated at level 1, for 3.8 s of
    one core against 0.15 s; its 100 Hz trace (float32 on :data:`armstone.sim.trace.GRID`, format
    /6) was 11.0 MB for about 19 s against 3 s deflated, read back in 1.0 s against 0.2 s (the trace
    is now :func:`save_npz_deflate` of :mod:`armstone.io.grid_delta` steps). The same arrays give the
    same bytes (zip members carry zipfile's fixed 1980 date, as ``numpy.savez`` writes them).

    Parameters
    ----------
    file : str, Path or binary file object
    arrays : mapping of str to array-like
        Member names without ``.npy``.
    """
    import zipfile

    _save_npz(zipfile.ZipFile(file, "w", compression=zipfile.ZIP_LZMA, allowZip64=True), arrays)


def save_npz_deflate(file: Any, arrays: Mapping[str, Any], level: int = 1) -> None:
    """Write ``arrays`` as an ``.npz`` deflated at ``level``, tables column by column.

    As :func:`save_npz_lzma` (a plain ``.npz``, Fortran order for 2-D or larger, the same bytes for
    the same arrays) with zip's ordinary deflate. Level 1 (chosen here, measured on a bowtie layer's
    trace as :mod:`armstone.io.grid_delta` steps, the compression alone): 13.0 MB in 0.44 s of CPU;
    level 2 12.9 MB in 0.50 s, level 3 12.6 MB in 1.1 s, level 6 (``numpy.savez_compressed``'s) 12.1 MB
    in 3.1-3.8 s, level 9 11.5 MB in 16 s (``benchmarks/bench_trace_io.py`` times the whole writer).
    """
    import zipfile

    _save_npz(zipfile.ZipFile(file, "w", compression=zipfile.ZIP_DEFLATED, compresslevel=level, allowZip64=True),
              arrays)


def _save_npz(zf: Any, arrays: Mapping[str, Any]) -> None:
    with zf:
        for name, value in arrays.items():
            a = np.asanyarray(value)
            if a.ndim >= 2:
                a = np.asfortranarray(a)
            with zf.open(name + ".npy", "w", force_zip64=True) as f:
                np.lib.format.write_array(f, a, allow_pickle=False)


class FolderFile:
    """Mixin of a class stored as one file, :attr:`FILE`, in an artifact's folder.

    The class has ``save(path)`` and a ``load(path)`` classmethod; :attr:`WHAT` names it in errors.
    """

    FILE: str
    WHAT: str

    def save_dir(self, directory: str | Path) -> Path:
        """``save`` into ``directory`` as :attr:`FILE`; returns the file's path."""
        path = Path(directory) / self.FILE
        path.parent.mkdir(parents=True, exist_ok=True)
        self.save(path)  # type: ignore[attr-defined]
        return path

    @classmethod
    def load_dir(cls, directory: str | Path):
        """``load`` of :attr:`FILE` in ``directory``; a missing file names the artifact."""
        path = Path(directory) / cls.FILE
        if not path.is_file():
            raise ArtifactContentError(cls.WHAT, path, None, [])
        return cls.load(path)  # type: ignore[attr-defined]


class LayerFile:
    """Mixin of a class stored per layer, as ``layer<L>/FILE`` in an artifact's folder.

    The class has ``save(path)`` and a ``load(path)`` classmethod; :attr:`WHAT` names it in errors.
    """

    FILE: str
    WHAT: str

    @classmethod
    def layer_path(cls, directory: str | Path, layer: int) -> Path:
        """Where layer ``layer``'s file is (or goes) under ``directory``."""
        return layer_file(directory, layer, cls.FILE)

    @classmethod
    def has_layer(cls, directory: str | Path, layer: int) -> bool:
        return cls.layer_path(directory, layer).is_file()

    @classmethod
    def load_layer(cls, directory: str | Path, layer: int):
        """``load`` of layer ``layer``; a missing file names the artifact and the layer."""
        path = cls.layer_path(directory, layer)
        if not path.is_file():
            raise ArtifactContentError(f"{cls.WHAT} of layer {layer}", path, None, [])
        return cls.load(path)  # type: ignore[attr-defined]

    @classmethod
    def layers(cls, directory: str | Path) -> list[int]:
        """The layers of ``directory`` that have the file, ascending."""
        return layers_in(directory, cls.FILE)


def read_json(path: str | Path, what: str) -> dict[str, Any]:
    """A JSON object file of an artifact; a missing file names the artifact (the whole file is
    the artifact's contract here, unlike :func:`open_npz`)."""
    path = Path(path)
    try:
        return json.loads(path.read_text())
    except FileNotFoundError:
        raise ArtifactContentError(what, path, None, []) from None


def require(doc: Mapping[str, Any], key: str, what: str, path: str | Path) -> Any:
    """``doc[key]``, or :class:`ArtifactContentError` naming the artifact when it is absent."""
    if key not in doc:
        raise ArtifactContentError(what, Path(path), key, sorted(doc))
    return doc[key]
