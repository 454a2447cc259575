"""The SDK-written MCAP: official schemas, bulk-encoded protobuf equal to the SDK's own messages,
plottable channels, every compression, the same bytes for the same messages."""

from __future__ import annotations

import numpy as np
import pytest
from mcap.reader import make_reader

from armstone.io.foxglove_log import FoxgloveLog, encode_frame_transforms, encode_plot_rows, plot_schema, varint


def _cls(name, data):
    from google.protobuf import descriptor_pb2, descriptor_pool, message_factory

    pool = descriptor_pool.DescriptorPool()
    for f in descriptor_pb2.FileDescriptorSet.FromString(data).file:
        pool.Add(f)
    return message_factory.GetMessageClass(pool.FindMessageTypeByName(name))


def test_bulk_frame_transforms_decode_as_the_sdks_own():
    from foxglove.messages import FrameTransform, FrameTransforms, Quaternion, Timestamp, Vector3

    rng = np.random.default_rng(0)
    n, frames = 300, [("world", "base"), ("base", "a_longer_frame_name"), ("x", "y")]
    t = np.sort(rng.integers(0, 4 * 10**18, n))
    t[:3] = [0, 10**9, 7]  # zero seconds, zero nanoseconds
    xyz, q = rng.normal(size=(n, 3, 3)), rng.normal(size=(n, 3, 4))
    xyz[0, 0] = 0.0
    s = FrameTransforms.get_schema()
    cls = _cls(s.name, s.data)
    for i, msg in enumerate(encode_frame_transforms(t, frames, xyz, q)):
        sdk = FrameTransforms(transforms=[FrameTransform(
            timestamp=Timestamp(sec=int(t[i]) // 10**9, nsec=int(t[i]) % 10**9), parent_frame_id=p, child_frame_id=c,
            translation=Vector3(x=xyz[i, j, 0], y=xyz[i, j, 1], z=xyz[i, j, 2]),
            rotation=Quaternion(x=q[i, j, 0], y=q[i, j, 1], z=q[i, j, 2], w=q[i, j, 3]))
            for j, (p, c) in enumerate(frames)]).encode()
        assert cls.FromString(msg) == cls.FromString(sdk), i


def test_plot_rows_decode_with_their_schema_nan_included():
    sch = plot_schema("armstone.Test", [f"f{i}" for i in range(20)])  # field numbers past 15 take two-byte tags
    vals = np.random.default_rng(1).normal(size=(7, 20))
    vals[2, 3], vals[4, 17] = np.nan, -np.inf
    cls = _cls(sch.name, sch.data)
    for row, msg in zip(vals, encode_plot_rows(sch, vals)):
        got = cls.FromString(msg)
        np.testing.assert_array_equal([getattr(got, f"f{i}") for i in range(20)], row)


def test_varint():
    assert [varint(v) for v in (0, 1, 127, 128, 300)] == [b"\x00", b"\x01", b"\x7f", b"\x80\x01", b"\xac\x02"]


@pytest.mark.parametrize("compression", ["zstd", "lz4", "none"])
def test_file_has_official_schemas_and_the_same_bytes_twice(tmp_path, compression):
    from foxglove.messages import SceneEntity

    def write(path):
        sch = plot_schema("armstone.P", ["a", "b"])
        t = 10**18 + np.arange(50) * 10_000_000
        with FoxgloveLog(path, compression=compression) as w:
            w.transforms("/tf", t, encode_frame_transforms(t, [("world", "base")], np.zeros((50, 1, 3)),
                                                           np.tile([0, 0, 0, 1.0], (50, 1, 1))))
            w.plot("/p", sch, t, np.ones((50, 2)))
            w.scene("/scene", int(t[0]), [SceneEntity(id="e", frame_id="world")])
            w.log(int(t[-1]), 2, "done")
            w.metadata("armstone.test", {"k": "v"})
        return path.read_bytes()

    assert write(tmp_path / "a.mcap") == write(tmp_path / "b.mcap")
    with open(tmp_path / "a.mcap", "rb") as f:
        r = make_reader(f)
        summary = r.get_summary()
        assert r.get_header().library.startswith("foxglove-sdk-python")
    got = {c.topic: summary.schemas[c.schema_id].name for c in summary.channels.values()}
    assert got == {"/tf": "foxglove.FrameTransforms", "/p": "armstone.P", "/scene": "foxglove.SceneUpdate",
                   "/log": "foxglove.Log"}
    assert summary.statistics.message_count == 102 and summary.statistics.message_start_time == 10**18


def test_unknown_compression_is_refused(tmp_path):
    with pytest.raises(ValueError, match="compression"):
        FoxgloveLog(tmp_path / "x.mcap", compression="gzip")


def test_a_failed_mcap_write_on_a_full_disk_is_reported_as_enospc(tmp_path):
    """The SDK's own error for a write that ran out of space becomes the OSError the engine knows."""
    import errno

    from armstone.io.foxglove_log import DISK_FULL_BYTES, disk_full_error

    sdk = RuntimeError("FoxgloveError: MCAP error: I/O error from writing, or reading a compression stream")
    full = disk_full_error(sdk, tmp_path / "log.mcap", 1024)
    assert isinstance(full, OSError) and full.errno == errno.ENOSPC
    assert full.filename == str(tmp_path / "log.mcap")
    # Space left, or another error: not a full disk, the original error stands.
    assert disk_full_error(sdk, tmp_path / "log.mcap", DISK_FULL_BYTES) is None
    assert disk_full_error(RuntimeError("FoxgloveError: channel closed"), tmp_path / "log.mcap", 0) is None
    assert disk_full_error(sdk, tmp_path / "log.mcap", -1) is None  # free space unknown
