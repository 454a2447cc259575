"""Foxglove logs through the official Foxglove SDK: ``foxglove.*`` protobuf schemas, its MCAP writer
and, optionally, its live WebSocket server on the same channels.

:class:`FoxgloveLog` owns one SDK :class:`foxglove.Context`: every channel made through it logs to
the MCAP file it opened and to any live server attached to the same context (``live=``). Three
kinds of channel:

* official messages (``foxglove.SceneUpdate``, ``foxglove.Log``) built with the SDK's classes;
* ``foxglove.FrameTransforms`` at the trace rate, whose protobuf bytes are encoded here in bulk
  (:func:`encode_frame_transforms`) against the SDK's own schema: the SDK's classes cost 7 us a
  transform, and a 28-minute layer has two million of them;
* armstone's plottable channels (``armstone.<Type>``): flat protobuf messages of doubles whose
  schema is made here (:func:`plot_schema`) and whose rows are encoded by numpy in one go.

Log time is what the caller passes (ns on the run's timeline, :mod:`armstone.io.run_clock`);
nothing reads the wall clock, so the same messages give the same bytes.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

_SEC = 1_000_000_000


def varint(n: int) -> bytes:
    """Protobuf base-128 varint of a non-negative integer."""
    out = bytearray()
    n = int(n)
    while True:
        b = n & 0x7F
        n >>= 7
        if n:
            out.append(b | 0x80)
        else:
            out.append(b)
            return bytes(out)


def _field(number: int, wire: int) -> bytes:
    return varint((number << 3) | wire)


def _ld(number: int, payload: bytes) -> bytes:
    """A length-delimited field."""
    return _field(number, 2) + varint(len(payload)) + payload


def _timestamp(t_ns: int) -> bytes:
    """``google.protobuf.Timestamp`` body of ``t_ns``."""
    sec, nsec = divmod(int(t_ns), _SEC)
    return (_field(1, 0) + varint(sec) if sec else b"") + (_field(2, 0) + varint(nsec) if nsec else b"")


def _double_block(tags: Sequence[bytes], values: np.ndarray) -> np.ndarray:
    """Rows of ``tag_0 float64_0 tag_1 float64_1 ...``: a packed structured array, one record a row."""
    values = np.ascontiguousarray(values, dtype="<f8")
    names: list[str] = []
    formats: list[Any] = []
    for i, t in enumerate(tags):
        names += [f"t{i}", f"v{i}"]
        formats += [("u1", (len(t),)), "<f8"]
    arr = np.empty(len(values), dtype=np.dtype({"names": names, "formats": formats}))
    for i, t in enumerate(tags):
        arr[f"t{i}"] = np.frombuffer(t, dtype="u1")
        arr[f"v{i}"] = values[:, i]
    return arr


_VEC3_TAGS = [_field(i, 1) for i in (1, 2, 3)]
_QUAT_TAGS = [_field(i, 1) for i in (1, 2, 3, 4)]


def encode_frame_transforms(t_ns: np.ndarray, frames: Sequence[tuple[str, str]], xyz: np.ndarray,
                            quat_xyzw: np.ndarray) -> list[bytes]:
    """``foxglove.FrameTransforms`` messages, one per time, each holding every frame pair.

    Every field is written, zeros included (valid protobuf; the SDK's own encoder leaves zeros
    out, so the bytes differ but decode to the same message).

    Parameters
    ----------
    t_ns : ndarray of int, shape (n,)
        Each message's time (the transforms' ``timestamp``), ns.
    frames : sequence of (parent, child), length k
    xyz : ndarray, shape (n, k, 3)
        Translation of each ``parent -> child`` (the child's origin in the parent frame), m.
    quat_xyzw : ndarray, shape (n, k, 4)
        Rotation of each, ``(x, y, z, w)``.
    """
    t_ns = np.asarray(t_ns, dtype=np.int64).reshape(-1)
    n, k = len(t_ns), len(frames)
    xyz = np.asarray(xyz, dtype=np.float64).reshape(n, k, 3)
    quat = np.asarray(quat_xyzw, dtype=np.float64).reshape(n, k, 4)
    names = [_ld(2, p.encode()) + _ld(3, c.encode()) for p, c in frames]
    # translation (field 4): 3 tagged doubles, 27 bytes; rotation (field 5): 4 of them, 36 bytes
    tr = _double_block(_VEC3_TAGS, xyz.reshape(n * k, 3)).view(np.uint8).reshape(n, k, 27)
    ro = _double_block(_QUAT_TAGS, quat.reshape(n * k, 4)).view(np.uint8).reshape(n, k, 36)
    tr_head, ro_head = _field(4, 2) + varint(27), _field(5, 2) + varint(36)
    stamps = [_timestamp(tn) for tn in t_ns.tolist()]
    out: list[bytes] = [b""] * n
    # Rows whose timestamp encodes to the same length have one fixed layout: fill them as a block.
    by_len: dict[int, list[int]] = {}
    for i, st in enumerate(stamps):
        by_len.setdefault(len(st), []).append(i)
    for L, rows in by_len.items():
        idx = np.asarray(rows)
        ts_field = _field(1, 2) + varint(L)
        template, slots = bytearray(), []
        for j in range(k):
            body_len = len(ts_field) + L + len(names[j]) + len(tr_head) + 27 + len(ro_head) + 36
            template += _field(1, 2) + varint(body_len) + ts_field
            at_ts = len(template)
            template += bytes(L) + names[j] + tr_head
            at_tr = len(template)
            template += bytes(27) + ro_head
            at_ro = len(template)
            template += bytes(36)
            slots.append((at_ts, at_tr, at_ro))
        block = np.tile(np.frombuffer(bytes(template), dtype=np.uint8), (len(idx), 1))
        ts = np.frombuffer(b"".join(stamps[i] for i in rows), dtype=np.uint8).reshape(len(idx), L)
        for j, (at_ts, at_tr, at_ro) in enumerate(slots):
            block[:, at_ts:at_ts + L] = ts
            block[:, at_tr:at_tr + 27] = tr[idx, j]
            block[:, at_ro:at_ro + 36] = ro[idx, j]
        size, data = block.shape[1], block.tobytes()
        for r, i in enumerate(rows):
            out[i] = data[r * size:(r + 1) * size]
    return out


@dataclass(frozen=True)
class PlotSchema:
    """A flat protobuf message ``armstone.<Type>`` of double fields, numbered from 1 in order."""

    name: str
    fields: tuple[str, ...]
    data: bytes  # a serialized google.protobuf.FileDescriptorSet


def plot_schema(name: str, fields: Sequence[str]) -> PlotSchema:
    """The schema of a plottable channel: ``name`` (``armstone.TrackingError``), one double per field."""
    from google.protobuf import descriptor_pb2

    package, _, short = name.rpartition(".")
    fdp = descriptor_pb2.FileDescriptorProto(name=f"{name.replace('.', '/')}.proto", package=package, syntax="proto3")
    msg = fdp.message_type.add(name=short)
    for i, f in enumerate(fields):
        msg.field.add(name=f, number=i + 1, type=descriptor_pb2.FieldDescriptorProto.TYPE_DOUBLE,
                      label=descriptor_pb2.FieldDescriptorProto.LABEL_OPTIONAL)
    fds = descriptor_pb2.FileDescriptorSet(file=[fdp])
    return PlotSchema(name, tuple(fields), fds.SerializeToString(deterministic=True))


def encode_plot_rows(schema: PlotSchema, values: np.ndarray) -> list[bytes]:
    """One message per row of ``values`` (shape (n, len(fields))), every field written (NaN included)."""
    values = np.asarray(values, dtype=np.float64).reshape(-1, len(schema.fields))
    rows = _double_block([_field(i + 1, 1) for i in range(len(schema.fields))], values)
    size = rows.dtype.itemsize if len(schema.fields) else 0
    data = rows.tobytes()
    return [data[i * size:(i + 1) * size] for i in range(len(values))]


class FoxgloveLog:
    """An MCAP file written by the Foxglove SDK; use as a context manager.

    Parameters
    ----------
    path : str or Path or None
        The MCAP file (replaced if it exists); None writes no file, and the messages go only to
        the sinks of ``context`` (a live server).
    compression : {"zstd", "lz4", "none"}
    chunk_size : int
        Bytes per chunk before compression.
    context : foxglove.Context, optional
        Log into this context (a live server may be attached to it); default: a new one.
    """

    def __init__(self, path: str | Path | None, *, compression: str = "zstd", chunk_size: int = 4 * 1024 * 1024,
                 context: Any = None) -> None:
        import foxglove
        from foxglove.mcap import MCAPCompression, MCAPWriteOptions

        kinds = {"zstd": MCAPCompression.Zstd, "lz4": MCAPCompression.Lz4, "none": None}
        if compression not in kinds:
            raise ValueError(f"compression must be one of {sorted(kinds)}, got {compression!r}")
        self.path = None if path is None else Path(path)
        self.context = context if context is not None else foxglove.Context()
        self._writer = None
        if self.path is not None:
            self.path.parent.mkdir(parents=True, exist_ok=True)
            # One compression thread: the same input gives the same bytes, and the machine's cores
            # stay with the simulation.
            opts = MCAPWriteOptions(compression=kinds[compression], profile="", chunk_size=chunk_size,
                                    compression_threads=0)
            self._writer = foxglove.open_mcap(self.path, allow_overwrite=True, context=self.context,
                                              writer_options=opts)
        self._channels: dict[str, Any] = {}
        self.count = 0

    # ------------------------------------------------------------------ channels
    def _typed(self, topic: str, cls_name: str) -> Any:
        if topic not in self._channels:
            import foxglove.channels as ch

            self._channels[topic] = getattr(ch, cls_name)(topic, context=self.context)
        return self._channels[topic]

    def channel(self, topic: str, schema_name: str, schema_encoding: str, data: bytes, message_encoding: str) -> Any:
        """The channel of ``topic`` with that schema, made (and advertised) on first use."""
        return self._raw(topic, schema_name, schema_encoding, data, message_encoding)

    def _raw(self, topic: str, schema_name: str, schema_encoding: str, data: bytes, message_encoding: str) -> Any:
        if topic not in self._channels:
            from foxglove import Channel, Schema

            self._channels[topic] = Channel(topic, message_encoding=message_encoding, context=self.context,
                                            schema=Schema(name=schema_name, encoding=schema_encoding, data=data))
        return self._channels[topic]

    def scene(self, topic: str, t_ns: int, entities: Sequence[Any]) -> None:
        """A ``foxglove.SceneUpdate`` adding (or replacing) ``entities`` (``foxglove.messages.SceneEntity``)."""
        from foxglove.messages import SceneUpdate

        self._typed(topic, "SceneUpdateChannel").log(SceneUpdate(entities=list(entities)), log_time=int(t_ns))
        self.count += 1

    def transforms(self, topic: str, t_ns: np.ndarray, messages: Sequence[bytes]) -> None:
        """``foxglove.FrameTransforms`` messages encoded by :func:`encode_frame_transforms`."""
        from foxglove.messages import FrameTransforms

        s = FrameTransforms.get_schema()
        ch = self._raw(topic, s.name, s.encoding, s.data, "protobuf")
        for tn, msg in zip(np.asarray(t_ns, dtype=np.int64).tolist(), messages):
            ch.log(msg, log_time=tn)
        self.count += len(messages)

    def plot(self, topic: str, schema: PlotSchema, t_ns: np.ndarray, values: np.ndarray) -> None:
        """One plottable message per row of ``values`` at ``t_ns``."""
        ch = self._raw(topic, schema.name, "protobuf", schema.data, "protobuf")
        msgs = encode_plot_rows(schema, values)
        for tn, msg in zip(np.asarray(t_ns, dtype=np.int64).tolist(), msgs):
            ch.log(msg, log_time=tn)
        self.count += len(msgs)

    def robot_description(self, t_ns: int, urdf: str, topic: str = "/robot_description") -> None:
        """The URDF as ``std_msgs/msg/String`` (CDR): the topic Foxglove's 3D panel loads a robot from."""
        data = urdf.encode()
        # CDR: 4-byte encapsulation header (little endian), uint32 length with the NUL, the bytes, NUL.
        msg = b"\x00\x01\x00\x00" + (len(data) + 1).to_bytes(4, "little") + data + b"\x00"
        self._raw(topic, "std_msgs/msg/String", "ros2msg", b"string data", "cdr").log(msg, log_time=int(t_ns))
        self.count += 1

    def log(self, t_ns: int, level: int, message: str, name: str = "armstone") -> None:
        """A ``foxglove.Log`` on ``/log`` (2 info, 3 warning, 4 error)."""
        from foxglove.messages import Log, LogLevel

        levels = {1: LogLevel.Debug, 2: LogLevel.Info, 3: LogLevel.Warning, 4: LogLevel.Error, 5: LogLevel.Fatal}
        self._typed("/log", "LogChannel").log(
            Log(timestamp=timestamp(t_ns), level=levels.get(level, LogLevel.Unknown), message=message, name=name),
            log_time=int(t_ns))
        self.count += 1

    def metadata(self, name: str, data: dict[str, str]) -> None:
        """An MCAP metadata record of key/value strings (Foxglove's data source info shows it)."""
        if self._writer is not None:
            self._writer.write_metadata(name, {str(k): str(v) for k, v in data.items()})

    def close(self) -> None:
        for ch in self._channels.values():
            ch.close()
        self._channels.clear()
        if self._writer is not None:
            writer, self._writer = self._writer, None
            try:
                writer.close()
            except Exception as exc:  # foxglove raises its own error for a failed write, not OSError
                full = disk_full_error(exc, self.path, _free_bytes(self.path.parent))
                if full is None:
                    raise
                raise full from exc

    def __enter__(self) -> FoxgloveLog:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


#: Below this many free bytes, a failed MCAP write is taken for a full disk (the writer's chunks are
#: 4 MiB; chosen here).
DISK_FULL_BYTES = 8 * 1024 * 1024


def _free_bytes(folder: Path) -> int:
    import os

    try:
        st = os.statvfs(folder)
    except OSError:
        return -1
    return st.f_bavail * st.f_frsize


def disk_full_error(exc: BaseException, path: Path | None, free_bytes: int) -> OSError | None:
    """The ``OSError(ENOSPC)`` a failed MCAP write on a full disk stands for, or None.

    The Foxglove SDK reports a write that ran out of space as ``FoxgloveError: MCAP error: I/O error
    ...`` (a RuntimeError; its per-message errors name ``StorageFull`` on stderr), so the engine,
    which tells a full disk from a stage's own failure by ``errno``, would blame the stage.
    """
    import errno

    if "I/O error" not in str(exc) or not 0 <= free_bytes < DISK_FULL_BYTES:
        return None
    return OSError(errno.ENOSPC, f"no space left on the device writing the MCAP log ({free_bytes} bytes free)",
                   str(path) if path is not None else None)


def timestamp(t_ns: int) -> Any:
    """``foxglove.messages.Timestamp`` of integer nanoseconds."""
    from foxglove.messages import Timestamp

    sec, nsec = divmod(int(t_ns), _SEC)
    return Timestamp(sec=sec, nsec=nsec)
