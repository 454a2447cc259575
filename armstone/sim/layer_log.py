"""The MCAP log of one simulated layer, laid out for Foxglove's 3D and Plot panels.

Written with the Foxglove SDK (:mod:`armstone.io.foxglove_log`): official ``foxglove.*`` protobuf
schemas, and protobuf ``armstone.*`` messages for the plots. Log times are on the run's timeline:
``start_ns`` (this layer's start, :mod:`armstone.io.run_clock`) plus the trace's time, so the
layers of a run follow one another. Topics:

``/robot_description`` (``std_msgs/msg/String``, once)
    The robot's URDF: Foxglove's 3D panel loads a robot from this topic.
``/tf`` (``foxglove.FrameTransforms``, ``transform_rate_hz``)
    ``world -> base`` (true), ``base -> nozzle_true`` (the true nozzle, sag and jitter included),
    ``world -> base_estimate`` (what the controller saw), ``world -> nozzle_reference``, and with a
    robot every URDF joint's ``parent -> child`` from the true joint positions (``base ->
    <root link>``, ``mobile_base -> link_base``, ``link_base -> link1`` .. ``link6 -> nozzle``).
``/scene/robot`` (``foxglove.SceneUpdate``, once)
    Each link's visual (the URDF's meshes, embedded) locked to its frame, and the nozzle tip.
``/scene/reference``, ``/scene/earlier_beads`` (``foxglove.SceneUpdate``, once)
    The layer's print path and base reference, beads of earlier layers.
``/scene/bead`` (``foxglove.SceneUpdate``, ``scene_rate_hz``)
    The bead laid since the previous update, as a new persistent entity: the bead grows.
``/errors`` (``armstone.TrackingError``), ``/state`` (``armstone.RobotState``), ``/solver`` (``armstone.SolverStats``)
    Plottable doubles: end-effector and base errors, joints and commands, solver statistics.
``/log`` (``foxglove.Log``)
    Each injected fault at its onset, each stop and each resume of a recovery
    (:mod:`armstone.sim.recovery`), and how the layer ended.

The doubles of ``/tf`` and the plots are on the trace's 2^-20 grid in float32 (:func:`log_values`):
the trace they come from is stored so. Metadata ``armstone.layer``: one key per fact (lists joined with ``, ``, nested keys dotted).
Nothing wall-clock goes in (no solve times, no wall time): the log is the same for the same
inputs. Solve times are in the layer's timings file beside it.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from armstone.io.foxglove_log import FoxgloveLog, encode_frame_transforms, plot_schema, timestamp
from armstone.sim.log_robot import RobotForLog, link_frames
from armstone.sim.timeline import rate_ticks
from armstone.sim.trace import GRID, TIMING_META, SimTrace, wrap_angle


@dataclass(frozen=True)
class LogRates:
    """How densely each kind of topic is written (Hz); 0 leaves a topic out."""

    transform_rate_hz: float
    plot_rate_hz: float
    scene_rate_hz: float
    scene_point_spacing_m: float
    compression: str = "zstd"
    state_rate_hz: float | None = None  # /state; None: plot_rate_hz


def log_values(a: np.ndarray, grid: bool = True) -> np.ndarray:
    """``a`` as the log's doubles carry it: on the trace's 2^-20 grid (:data:`armstone.sim.trace.GRID`),
    rounded to float32, held as float64.

    The log is drawn from the trace as stored (float32 on that grid): a value computed from it (a
    link frame from the joints, an error from two poses) is no more accurate, and its float64 low
    bits are noise that does not compress. Rounded, the zeroed bits do: bowtie layer 0's log
    28.1 -> 22.1 MB with float32 alone (/tf 12.5 -> 7.3 MB, /errors 3.8 -> 3.1 MB), 18.9 MB on the
    grid. ``grid=False``: float32 alone (the barriers, stored so).
    """
    a = np.asarray(a, dtype=np.float64)
    if grid:
        a = np.round(a / GRID) * GRID
    return a.astype(np.float32).astype(np.float64)


def _every(t_s: np.ndarray, rate_hz: float) -> np.ndarray:
    return np.flatnonzero(rate_ticks(t_s, rate_hz))


def thin_polyline(points: np.ndarray, spacing_m: float) -> np.ndarray:
    """Keep points at least ``spacing_m`` apart along the polyline (and the last one)."""
    if len(points) < 3 or spacing_m <= 0:
        return points
    s = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(points, axis=0), axis=1))])
    slot = np.floor(s / spacing_m).astype(np.int64)
    keep = np.ones(len(points), dtype=bool)
    keep[1:] = slot[1:] != slot[:-1]
    keep[-1] = True
    return points[keep]


def _runs(mask: np.ndarray) -> list[tuple[int, int]]:
    """``[start, stop)`` of each run of True."""
    d = np.diff(np.concatenate([[0], mask.astype(np.int8), [0]]))
    return list(zip(np.flatnonzero(d == 1), np.flatnonzero(d == -1)))


def _flat(meta: dict[str, Any], prefix: str = "") -> dict[str, str]:
    """Metadata as key/value strings: nested keys dotted, lists joined with ``, ``."""
    out: dict[str, str] = {}
    for k, v in sorted(meta.items()):
        key = f"{prefix}{k}"
        if isinstance(v, dict):
            out.update(_flat(v, key + "."))
        elif isinstance(v, (list, tuple)):
            out[key] = ", ".join(str(x) for x in v)
        elif isinstance(v, float):
            out[key] = "%.9g" % v
        else:
            out[key] = str(v)
    return out


def _frames(trace: SimTrace, idx: np.ndarray, robot: RobotForLog | None):
    """Frame pairs, translations (n, k, 3) and quaternions (n, k, 4) wxyz at the kept ticks."""
    from armstone.io.ros2_bag import base2nozzle

    bt, be = trace.base_true[idx], trace.base_est[idx]
    ref = trace.ee_ref[idx]
    n = len(idx)
    zero = np.zeros(n)

    def yaw_quat(yaw):
        return np.column_stack([np.cos(0.5 * yaw), zero, zero, np.sin(0.5 * yaw)])

    b2n_p, b2n_q = base2nozzle(bt, trace.ee_true[idx])
    frames = [("world", "base"), ("base", "nozzle_true"), ("world", "base_estimate"), ("world", "nozzle_reference")]
    xyz = [np.column_stack([bt[:, :2], zero]), b2n_p, np.column_stack([be[:, :2], zero]), ref[:, :3]]
    quat = [yaw_quat(bt[:, 2]), b2n_q, yaw_quat(be[:, 2]), ref[:, 3:]]
    xyz_a, quat_a = np.stack(xyz, axis=1), np.stack(quat, axis=1)
    if robot is not None:
        lf, lx, lq = link_frames(robot, trace.q[idx])
        frames += [("base", robot.root_link), *lf]
        xyz_a = np.concatenate([xyz_a, np.zeros((n, 1, 3)), lx], axis=1)
        ident = np.tile([1.0, 0.0, 0.0, 0.0], (n, 1, 1))
        quat_a = np.concatenate([quat_a, ident, lq], axis=1)
    return frames, xyz_a, quat_a


def _pose(xyz=(0.0, 0.0, 0.0), quat_wxyz=(1.0, 0.0, 0.0, 0.0)):
    from foxglove.messages import Pose, Quaternion, Vector3

    w, x, y, z = (float(v) for v in quat_wxyz)
    return Pose(position=Vector3(x=float(xyz[0]), y=float(xyz[1]), z=float(xyz[2])),
                orientation=Quaternion(x=x, y=y, z=z, w=w))


def _color(rgba):
    from foxglove.messages import Color

    r, g, b, a = (float(v) for v in rgba)
    return Color(r=r, g=g, b=b, a=a)


def line_entity(t_ns: int, entity_id: str, frame_id: str, points_xyz: np.ndarray, rgba, thickness: float,
                 metadata: dict[str, str] | None = None):
    from foxglove.messages import KeyValuePair, LinePrimitive, LinePrimitiveLineType, Point3, SceneEntity

    pts = [Point3(x=p[0], y=p[1], z=p[2]) for p in np.asarray(points_xyz, dtype=float).tolist()]
    line = LinePrimitive(type=LinePrimitiveLineType.LineStrip, pose=_pose(), thickness=float(thickness),
                         scale_invariant=False, points=pts, color=_color(rgba))
    return SceneEntity(timestamp=timestamp(t_ns), frame_id=frame_id, id=entity_id, lines=[line],
                       metadata=[KeyValuePair(key=k, value=v) for k, v in (metadata or {}).items()])


def robot_entities(t_ns: int, robot: RobotForLog | None, base_size_m, bead_width_m: float) -> list:
    from foxglove.messages import CubePrimitive, CylinderPrimitive, ModelPrimitive, SceneEntity, SpherePrimitive, Vector3

    from armstone.robot.rotations import quat_wxyz_from_matrix

    ts = timestamp(t_ns)
    ents = []
    if robot is None:
        L, W, H = (float(v) for v in base_size_m)
        ents.append(SceneEntity(timestamp=ts, frame_id="base", id="base_box", frame_locked=True, cubes=[
            CubePrimitive(pose=_pose((0.0, 0.0, 0.5 * H)), size=Vector3(x=L, y=W, z=H), color=_color((0.9, 0.6, 0.2, 0.5)))]))
    else:
        for i, v in enumerate(robot.visuals):
            pose = _pose(v.link2visual[:3, 3], quat_wxyz_from_matrix(v.link2visual[:3, :3]))
            size = Vector3(x=float(v.size[0]), y=float(v.size[1]), z=float(v.size[2]))
            if v.kind == "mesh":
                prim = {"models": [ModelPrimitive(pose=pose, scale=size, color=_color(v.rgba), override_color=True,
                                                  media_type=v.media_type, data=v.data)]}
            elif v.kind == "box":
                prim = {"cubes": [CubePrimitive(pose=pose, size=size, color=_color(v.rgba))]}
            else:
                prim = {"cylinders": [CylinderPrimitive(pose=pose, size=size, bottom_scale=1.0, top_scale=1.0,
                                                        color=_color(v.rgba))]}
            ents.append(SceneEntity(timestamp=ts, frame_id=v.link, id=f"visual_{v.link}_{i}", frame_locked=True, **prim))
    d = 2.0 * bead_width_m
    ents.append(SceneEntity(timestamp=ts, frame_id="nozzle_true", id="nozzle_tip", frame_locked=True, spheres=[
        SpherePrimitive(pose=_pose(), size=Vector3(x=d, y=d, z=d), color=_color((1.0, 0.2, 0.2, 1.0)))]))
    return ents


def fault_log_entries(meta: dict[str, Any]) -> list[tuple[float, int, str]]:
    """``(t_s, level, message)`` of each fault, stop and resume a trace's ``meta`` records, in time order."""
    out: list[tuple[float, int, str]] = []
    for f in meta.get("faults", []):
        extra = f", {100 * f['size_m']:.1f} cm at {f['direction_rad']:.2f} rad" if f["kind"] in ("wheel_slip", "loc_jump") else ""
        out.append((float(f["t_s"]), 3, f"fault {f['index']}: {f['kind']} for {f['duration_s']:.2f} s{extra}"))
    for r in meta.get("recoveries", []):
        out.append((float(r["t_detect_s"]), 3, f"stopped extruding ({r['kind']}, detected after "
                    f"{r['detected_after_s']:.2f} s): {r['reason']}"))
        if r.get("resumed"):
            out.append((float(r["t_resume_s"]), 2, f"resumed at s = {r['s_resume_m']:.3f} m (printed to "
                        f"{r['s_printed_m']:.3f} m, last good {r['s_good_m']:.3f} m) after re-planning the rest of the layer"))
    return sorted(out, key=lambda e: e[0])


def write_layer_log(
    path: str | Path,
    trace: SimTrace,
    rates: LogRates,
    *,
    print_path_xyz: np.ndarray,
    base_path_xyyaw: np.ndarray,
    earlier_beads_xyz: Sequence[np.ndarray] = (),
    base_size_m: Sequence[float] = (0.8, 0.62, 0.3),
    bead_width_m: float = 0.006,
    start_ns: int = 0,
    robot: RobotForLog | None = None,
    context: Any = None,
) -> Path:
    """Write the MCAP log of ``trace``.

    Parameters
    ----------
    path : str or Path
    trace : SimTrace
    rates : LogRates
    print_path_xyz : ndarray, shape (m, 3)
        The layer's reference print path.
    base_path_xyyaw : ndarray, shape (k, 3)
        The layer's base reference.
    earlier_beads_xyz : sequence of ndarray (j, 3)
        Extruded points of each earlier layer.
    base_size_m : (float, float, float)
        The base box drawn without a robot (it spans z in [0, height] in ``base``).
    bead_width_m : float
        Line thickness of the bead and the path.
    start_ns : int
        The layer's start on the run's timeline, ns since the Unix epoch.
    robot : RobotForLog, optional
        The robot's URDF, joints and visuals: the arm is drawn and every link gets a frame.
    context : foxglove.Context, optional
        Log into this SDK context (a live server may be attached to it).

    Returns
    -------
    Path
    """
    t = trace.t_s
    t_ns_all = int(start_ns) + np.round((t - (t[0] if len(t) else 0.0)) * 1e9).astype(np.int64)
    t0 = int(start_ns)
    spacing = rates.scene_point_spacing_m
    with FoxgloveLog(path, compression=rates.compression, context=context) as w:
        w.metadata("armstone.layer", {"layer": str(trace.layer), "printed_as": str(trace.layer + 1),
                                      **_flat({k: v for k, v in trace.meta.items() if k not in TIMING_META})})
        if robot is not None:
            w.robot_description(t0, robot.urdf)
        w.scene("/scene/robot", t0, robot_entities(t0, robot, base_size_m, bead_width_m))
        path_pts = thin_polyline(np.asarray(print_path_xyz, dtype=float), spacing)
        base_pts = np.asarray(base_path_xyyaw, dtype=float)
        base_pts = thin_polyline(np.column_stack([base_pts[:, :2], np.zeros(len(base_pts))]), spacing)
        w.scene("/scene/reference", t0, [
            line_entity(t0, "print_path", "world", path_pts, (0.2, 0.5, 1.0, 0.6), bead_width_m,
                         metadata={"layer": str(trace.layer)}),
            line_entity(t0, "base_reference", "world", base_pts, (0.2, 0.8, 0.3, 0.8), 0.01),
        ])
        earlier = [line_entity(t0, f"layer{i}", "world", thin_polyline(np.asarray(p, float), spacing), (0.6, 0.6, 0.6, 1.0),
                                bead_width_m)
                   for i, p in enumerate(earlier_beads_xyz) if len(p)]
        if earlier:
            w.scene("/scene/earlier_beads", t0, earlier)
        if len(t) == 0:
            return Path(path)

        idx = _every(t, rates.transform_rate_hz)
        if len(idx):
            frames, xyz, quat = _frames(trace, idx, robot)
            quat_xyzw = np.concatenate([quat[..., 1:], quat[..., :1]], axis=-1)
            w.transforms("/tf", t_ns_all[idx], encode_frame_transforms(t_ns_all[idx], frames, log_values(xyz),
                                                                       log_values(quat_xyzw)))

        idx = _every(t, rates.scene_rate_hz)
        if len(idx):
            edges = np.append(idx[1:], len(t))
            start = 0
            for k, stop in enumerate(edges):
                # Overlap one sample so consecutive pieces join.
                lo = max(start - 1, 0)
                mask = trace.extruding[lo:stop]
                tn = int(t_ns_all[stop - 1])
                ents = [line_entity(tn, f"bead{k:06d}_{j}", "world", trace.ee_true[lo + a:lo + b, :3],
                                     (0.85, 0.35, 0.25, 1.0), bead_width_m)
                        for j, (a, b) in enumerate(_runs(mask)) if b - a >= 2]
                if ents:
                    w.scene("/scene/bead", tn, ents)
                start = stop

        idx = _every(t, rates.plot_rate_hz)
        if len(idx):
            err = (trace.ee_true[idx, :3] - trace.ee_ref[idx, :3]) * 1e3
            be = trace.base_true[idx] - trace.base_ref[idx]
            be[:, 2] = wrap_angle(be[:, 2])
            loc = trace.localisation_error()[idx]
            names = ["ee_error_mm", "ee_error_x_mm", "ee_error_y_mm", "ee_error_z_mm", "base_error_x_m",
                     "base_error_y_m", "base_error_yaw_rad", "region_r_minus_x_m", "region_r_minus_y_m",
                     "region_r_minus_yaw_rad", "region_r_plus_x_m", "region_r_plus_y_m", "region_r_plus_yaw_rad",
                     "outside_region", "localisation_error_m"]
            vals = np.column_stack([np.linalg.norm(err, axis=1), err, be, np.minimum(trace.region_r_minus[idx], 1e9),
                                    np.minimum(trace.region_r_plus[idx], 1e9),
                                    trace.outside_region()[idx].astype(float), np.linalg.norm(loc[:, :2], axis=1)])
            w.plot("/errors", plot_schema("armstone.TrackingError", names), t_ns_all[idx], log_values(vals))
        idx = _every(t, rates.plot_rate_hz if rates.state_rate_hz is None else rates.state_rate_hz)
        if len(idx):
            names = ([f"q{i + 1}_rad" for i in range(6)] + ["v_x_mps", "v_y_mps", "omega_radps"]
                     + [f"qd{i + 1}_radps" for i in range(6)] + ["base_v_x_mps", "base_v_y_mps", "base_omega_radps"])
            vals = np.column_stack([trace.q[idx], trace.u_cmd[idx, :3], trace.u_cmd[idx, 3:], trace.base_vel_true[idx]])
            w.plot("/state", plot_schema("armstone.RobotState", names), t_ns_all[idx], log_values(vals))

        upd = np.flatnonzero(trace.mpc_update)
        if len(upd):
            names = ["iterations"] + [f"barrier_{n}" for n in trace.barrier_names]
            vals = np.column_stack([trace.iterations[upd], trace.barrier[upd]])
            w.plot("/solver", plot_schema("armstone.SolverStats", names), t_ns_all[upd], log_values(vals, grid=False))

        t_first = float(t[0]) if len(t) else 0.0
        for ns, level, msg in fault_log_entries(trace.meta):
            w.log(t0 + int(round((ns - t_first) * 1e9)), level, msg)
        status = trace.meta.get("status", "complete")
        text = f"layer {trace.layer}: {status}" + (f": {trace.meta['message']}" if trace.meta.get("message") else "")
        w.log(int(t_ns_all[-1]), 4 if status != "complete" else 2, text)
    return Path(path)
