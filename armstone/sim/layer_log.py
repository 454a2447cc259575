"""The MCAP log of one simulated layer, laid out for Foxglove's 3D and Plot panels.

Topics (log time = simulation time from the layer start):

``/tf`` (``foxglove.FrameTransforms``, ``transform_rate_hz``)
    ``world -> base`` (true), ``base -> nozzle`` (true, sag and jitter included),
    ``world -> base_estimate`` (what the controller saw), ``world -> nozzle_reference``.
``/scene/reference``, ``/scene/earlier_beads``, ``/scene/robot`` (``foxglove.SceneUpdate``, once at t = 0)
    The layer's print path and base reference, beads of earlier layers, the base box (locked to
    ``base``) and the nozzle tip (locked to ``nozzle``).
``/scene/bead`` (``foxglove.SceneUpdate``, ``scene_rate_hz``)
    The bead laid since the previous update, as a new persistent entity: the bead grows.
``/errors`` (``armstone.TrackingError``, ``plot_rate_hz``)
    End-effector and base errors, region widths, localisation error.
``/state`` (``armstone.RobotState``, ``state_rate_hz``)
    Joint positions, commanded inputs, the base velocity rendered.
``/solver`` (``armstone.SolverStats``, at every MPC solve)
    Iterations, barrier values.
``/log`` (``foxglove.Log``)
    How the layer ended.

Nothing wall-clock goes in (no solve times, no wall time): the log is the same for the same
inputs. Solve times are in the layer's timings file beside it.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from armstone.io import foxglove_schemas as fs
from armstone.io.mcap_writer import (
    FoxgloveMcapWriter,
    cube_entity_json,
    frame_transform_json,
    line_entity_json,
    scene_update_json,
    sphere_entity_json,
    write_plot_rows,
)
from armstone.robot.rotations import matrix_from_quat_wxyz, quat_wxyz_from_matrix
from armstone.sim.timeline import rate_ticks
from armstone.sim.trace import TIMING_META, SimTrace, wrap_angle


@dataclass(frozen=True)
class LogRates:
    """How densely each kind of topic is written (Hz); 0 leaves a topic out."""

    transform_rate_hz: float
    plot_rate_hz: float
    scene_rate_hz: float
    scene_point_spacing_m: float
    compression: str = "zstd"
    state_rate_hz: float | None = None  # /state; None: plot_rate_hz


def _every(t_s: np.ndarray, rate_hz: float) -> np.ndarray:
    return np.flatnonzero(rate_ticks(t_s, rate_hz))


def _thin(points: np.ndarray, spacing_m: float) -> np.ndarray:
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


def _transform_messages(trace: SimTrace, idx: np.ndarray, t_ns: np.ndarray) -> list[str]:
    bt, be = trace.base_true[idx], trace.base_est[idx]
    ee, ref = trace.ee_true[idx], trace.ee_ref[idx]
    # base2nozzle = inv(world2base) @ world2nozzle, for every kept tick at once.
    c, s = np.cos(bt[:, 2]), np.sin(bt[:, 2])
    d = ee[:, :3] - np.column_stack([bt[:, 0], bt[:, 1], np.zeros(len(bt))])
    b2n_p = np.column_stack([c * d[:, 0] + s * d[:, 1], -s * d[:, 0] + c * d[:, 1], d[:, 2]])
    Rz_T = np.zeros((len(bt), 3, 3))
    Rz_T[:, 0, 0], Rz_T[:, 0, 1], Rz_T[:, 1, 0], Rz_T[:, 1, 1], Rz_T[:, 2, 2] = c, s, -s, c, 1.0
    b2n_q = quat_wxyz_from_matrix(Rz_T @ matrix_from_quat_wxyz(ee[:, 3:]))
    # One template for the whole message, filled from one row of numbers: the fast path for the
    # busiest topic (a 28-minute layer has 173 000 of these).
    def tf(parent: str, child: str) -> str:
        return ('{"timestamp":{"sec":%%d,"nsec":%%d},"parent_frame_id":"%s","child_frame_id":"%s",'
                '"translation":{"x":%%.9g,"y":%%.9g,"z":%%.9g},"rotation":{"x":%%.9g,"y":%%.9g,"z":%%.9g,"w":%%.9g}}'
                % (parent, child))

    template = '{"transforms":[%s,%s,%s,%s]}' % (tf("world", "base"), tf("base", "nozzle"),
                                                 tf("world", "base_estimate"), tf("world", "nozzle_reference"))
    sec, nsec = np.divmod(np.asarray(t_ns, dtype=np.int64), 1_000_000_000)
    zero = np.zeros(len(idx))
    hb, he = 0.5 * bt[:, 2], 0.5 * be[:, 2]
    cols = [
        sec, nsec, bt[:, 0], bt[:, 1], zero, zero, zero, np.sin(hb), np.cos(hb),
        sec, nsec, b2n_p[:, 0], b2n_p[:, 1], b2n_p[:, 2], b2n_q[:, 1], b2n_q[:, 2], b2n_q[:, 3], b2n_q[:, 0],
        sec, nsec, be[:, 0], be[:, 1], zero, zero, zero, np.sin(he), np.cos(he),
        sec, nsec, ref[:, 0], ref[:, 1], ref[:, 2], ref[:, 4], ref[:, 5], ref[:, 6], ref[:, 3],
    ]
    rows = np.column_stack(cols)  # sec, nsec as floats: exact below 2**53, and %d formats them
    finite = np.isfinite(rows).all(axis=1)
    out = []
    for i, row in enumerate(rows.tolist()):
        if finite[i]:
            out.append(template % tuple(row))
        else:
            tn = int(t_ns[i])
            out.append('{"transforms":[%s,%s,%s,%s]}' % (
                frame_transform_json(tn, "world", "base", (bt[i, 0], bt[i, 1], 0.0), (np.cos(hb[i]), 0.0, 0.0, np.sin(hb[i]))),
                frame_transform_json(tn, "base", "nozzle", b2n_p[i], b2n_q[i]),
                frame_transform_json(tn, "world", "base_estimate", (be[i, 0], be[i, 1], 0.0), (np.cos(he[i]), 0.0, 0.0, np.sin(he[i]))),
                frame_transform_json(tn, "world", "nozzle_reference", ref[i, :3], ref[i, 3:]),
            ))
    return out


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
        The base box (it spans z in [0, height] in ``base``).
    bead_width_m : float
        Line thickness of the bead and the path.

    Returns
    -------
    Path
    """
    t = trace.t_s
    t_ns_all = np.round(t * 1e9).astype(np.int64)
    t0 = int(t_ns_all[0]) if len(t) else 0
    with FoxgloveMcapWriter(path, compression=rates.compression) as w:
        w.metadata("armstone.layer", {"layer": trace.layer, "printed_as": trace.layer + 1,
                                      **{k: v for k, v in sorted(trace.meta.items()) if k not in TIMING_META}})
        scene = w.channel("/scene/reference", fs.SCENE_UPDATE)
        path_pts = _thin(np.asarray(print_path_xyz, dtype=float), rates.scene_point_spacing_m)
        base_pts = np.asarray(base_path_xyyaw, dtype=float)
        base_pts = _thin(np.column_stack([base_pts[:, :2], np.zeros(len(base_pts))]), rates.scene_point_spacing_m)
        w.write(scene, t0, scene_update_json([
            line_entity_json(t0, "print_path", "world", path_pts, (0.2, 0.5, 1.0, 0.6), bead_width_m,
                             metadata={"layer": str(trace.layer)}),
            line_entity_json(t0, "base_reference", "world", base_pts, (0.2, 0.8, 0.3, 0.8), 0.01),
        ]))
        earlier = [line_entity_json(t0, f"layer{i}", "world", _thin(np.asarray(p, float), rates.scene_point_spacing_m),
                                    (0.6, 0.6, 0.6, 1.0), bead_width_m, line_type=0)
                   for i, p in enumerate(earlier_beads_xyz) if len(p)]
        if earlier:
            w.write(w.channel("/scene/earlier_beads", fs.SCENE_UPDATE), t0, scene_update_json(earlier))
        L, W, H = (float(v) for v in base_size_m)
        w.write(w.channel("/scene/robot", fs.SCENE_UPDATE), t0, scene_update_json([
            cube_entity_json(t0, "base_box", "base", (0.0, 0.0, 0.5 * H), (L, W, H), (0.9, 0.6, 0.2, 0.5)),
            sphere_entity_json(t0, "nozzle_tip", "nozzle", 2.0 * bead_width_m, (1.0, 0.2, 0.2, 1.0)),
        ]))
        if len(t) == 0:
            return Path(path)

        idx = _every(t, rates.transform_rate_hz)
        if len(idx):
            tf = w.channel("/tf", fs.FRAME_TRANSFORMS)
            for tn, msg in zip(t_ns_all[idx], _transform_messages(trace, idx, t_ns_all[idx])):
                w.write(tf, int(tn), msg)

        idx = _every(t, rates.scene_rate_hz)
        if len(idx):
            bead = w.channel("/scene/bead", fs.SCENE_UPDATE)
            edges = np.append(idx[1:], len(t))
            start = 0
            for k, stop in enumerate(edges):
                # Overlap one sample so consecutive pieces join.
                lo = max(start - 1, 0)
                mask = trace.extruding[lo:stop]
                ents = [line_entity_json(int(t_ns_all[stop - 1]), f"bead{k:06d}_{j}", "world",
                                         trace.ee_true[lo + a:lo + b, :3], (0.85, 0.35, 0.25, 1.0), bead_width_m)
                        for j, (a, b) in enumerate(_runs(mask)) if b - a >= 2]
                if ents:
                    w.write(bead, int(t_ns_all[stop - 1]), scene_update_json(ents))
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
            w_err = w.channel("/errors", fs.plot_schema("armstone.TrackingError", "End-effector and base tracking errors",
                                                          {n: n for n in names}))
            write_plot_rows(w, w_err, t_ns_all[idx], names, vals)
        idx = _every(t, rates.plot_rate_hz if rates.state_rate_hz is None else rates.state_rate_hz)
        if len(idx):
            names = ([f"q{i + 1}_rad" for i in range(6)] + ["v_x_mps", "v_y_mps", "omega_radps"]
                     + [f"qd{i + 1}_radps" for i in range(6)] + ["base_v_x_mps", "base_v_y_mps", "base_omega_radps"])
            vals = np.column_stack([trace.q[idx], trace.u_cmd[idx, :3], trace.u_cmd[idx, 3:], trace.base_vel_true[idx]])
            w_state = w.channel("/state", fs.plot_schema("armstone.RobotState", "Joint positions, commands, base velocity",
                                                           {n: n for n in names}))
            write_plot_rows(w, w_state, t_ns_all[idx], names, vals)

        upd = np.flatnonzero(trace.mpc_update)
        if len(upd):
            names = ["iterations"] + [f"barrier_{n}" for n in trace.barrier_names]
            vals = np.column_stack([trace.iterations[upd], trace.barrier[upd]])
            w_sol = w.channel("/solver", fs.plot_schema("armstone.SolverStats", "MPC solve statistics", {n: n for n in names}))
            write_plot_rows(w, w_sol, t_ns_all[upd], names, vals)

        status = trace.meta.get("status", "complete")
        text = f"layer {trace.layer}: {status}" + (f": {trace.meta['message']}" if trace.meta.get("message") else "")
        w.log(int(t_ns_all[-1]), 4 if status != "complete" else 2, text)
    return Path(path)
