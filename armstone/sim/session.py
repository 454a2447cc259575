"""One print layer, start to files: references on the tick grid, start pose, closed loop, outputs.

:func:`simulate_print_layer` runs a layer from the planned base start pose with the arm on the
layer's first print point; :func:`write_layer_files` writes what the layer produced (the trace,
the deposited bead, the MCAP log and the command CSV) to the paths it is given.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from armstone.control.latency import LoopLatency
from armstone.errors import InputError
from armstone.io.commands_csv import write_commands_csv
from armstone.robot.model import RobotModel
from armstone.sim.bead import DepositedBead
from armstone.sim.layer_log import LogRates, write_layer_log
from armstone.sim.log_robot import RobotForLog
from armstone.sim.loop import ClosedLoopController, run_layer
from armstone.sim.plant import Plant
from armstone.sim.start_pose import start_configuration
from armstone.sim.timeline import LayerTimeline, sample_timeline, tick_times
from armstone.sim.trace import SimTrace


@dataclass(frozen=True)
class LayerReference:
    """A layer's print path and its base reference (and regions), on the layer's clock.

    Attributes
    ----------
    layer : int
    t_s, s_m : ndarray, shape (n,)
    xyz_m : ndarray, shape (n, 3)
    quat_wxyz : ndarray, shape (n, 4)
    extruding : ndarray of bool, shape (n,)
    base_t_s : ndarray, shape (m,)
    base_xyyaw : ndarray, shape (m, 3)
    region_t_s : ndarray, shape (k,) or None
    region_r_minus, region_r_plus : ndarray, shape (k, 3) or None
        Feasible-region bounds below and above the base reference (m, m, rad).
    print_heights : armstone.control.print_clearance.PrintHeightMap or None
        The printed structure up to this layer, for the MPC's clearance term
        (:func:`armstone.sim.print_heights.print_height_map`); None: the MPC does not see the print.
    """

    layer: int
    t_s: np.ndarray
    s_m: np.ndarray
    xyz_m: np.ndarray
    quat_wxyz: np.ndarray
    extruding: np.ndarray
    base_t_s: np.ndarray
    base_xyyaw: np.ndarray
    region_t_s: np.ndarray | None = None
    region_r_minus: np.ndarray | None = None
    region_r_plus: np.ndarray | None = None
    print_heights: Any = None

    def timeline(self, dt_s: float) -> LayerTimeline:
        """The references at the ticks ``0, dt, ..`` up to the layer's last sample."""
        if len(self.t_s) < 2:
            raise InputError(f"layer {self.layer} has fewer than two print samples")
        t = tick_times(float(self.t_s[-1] - self.t_s[0]), dt_s) + float(self.t_s[0])
        return sample_timeline(t, self.t_s, self.xyz_m, self.quat_wxyz, self.s_m, self.extruding,
                               self.base_t_s, self.base_xyyaw, self.region_t_s, self.region_r_minus,
                               self.region_r_plus)


def simulate_print_layer(
    ref: LayerReference,
    model: RobotModel,
    plant: Plant,
    localisation: Any,
    controller: ClosedLoopController,
    *,
    mpc_rate_hz: float,
    max_ee_error_m: float,
    q_start: np.ndarray | None = None,
    start_ik_seeds: int = 192,
    start_ik_restarts: int = 16,
    meta: dict[str, Any] | None = None,
    on_progress: Callable[[float], None] | None = None,
    timeline: LayerTimeline | None = None,
    latency: LoopLatency | None = None,
    compute_from_solve_time: bool = False,
    start_branch: str | None = None,
    monitor: Callable[[int, float, Any, np.ndarray], str | None] | None = None,
    start_lift_m: float = 0.0,
) -> SimTrace:
    """Simulate one layer in closed loop (see :func:`armstone.sim.loop.run_layer`, which takes
    ``latency``, ``compute_from_solve_time`` and ``monitor``).

    The base starts at the base reference's pose at the layer start, at rest; the arm at
    ``q_start`` or, when None, at the robot's nozzle IK solution for the first print point raised
    by ``start_lift_m`` (:func:`armstone.sim.start_pose.start_configuration`), in IK branch class
    ``start_branch`` when given.

    Raises
    ------
    InputError
        If the first print point is out of reach from the base start pose.
    SimulationDiverged
        With the partial trace.
    """
    tl = timeline if timeline is not None else ref.timeline(plant.dt)
    base0 = tl.base_ref[0].copy()
    if q_start is None:
        first = tl.ee_ref[0, :3] + np.array([0.0, 0.0, start_lift_m])
        q0 = start_configuration(model, base0, first, tl.ee_ref[0, 3:], candidate_seeds=start_ik_seeds,
                                 restarts=start_ik_restarts, branch=start_branch)
    else:
        q0 = np.asarray(q_start, dtype=np.float64)
        if q0.shape != (model.n_joints,):
            raise InputError(f"q_start needs {model.n_joints} joint positions, got {q0.shape}", key="q_start")
    return run_layer(ref.layer, plant, localisation, controller, tl, base0, q0, mpc_rate_hz=mpc_rate_hz,
                     max_ee_error_m=max_ee_error_m, latency=latency, compute_from_solve_time=compute_from_solve_time,
                     meta=meta, on_progress=on_progress, monitor=monitor)


def write_layer_files(
    trace: SimTrace,
    ref: LayerReference,
    *,
    trace_path: Path,
    bead_path: Path,
    log_path: Path | None,
    commands_path: Path | None,
    rates: LogRates,
    earlier: Sequence[DepositedBead],
    base_size_m: Sequence[float],
    bead_width_m: float,
    timings_path: Path | None = None,
    start_ns: int = 0,
    robot: RobotForLog | None = None,
) -> dict[str, float]:
    """Write the layer's files (the trace's wall-clock fields to ``timings_path``); return how
    long each took (``write_*_s``, wall seconds). The log starts at ``start_ns`` on the run's
    timeline and draws ``robot`` (its URDF, link frames and visuals) when given."""
    timings: dict[str, float] = {}
    t0 = time.perf_counter()
    trace.save(trace_path, timings_path)
    timings["write_trace_s"] = time.perf_counter() - t0
    t0 = time.perf_counter()
    DepositedBead.from_trace(trace).save(bead_path)
    timings["write_bead_s"] = time.perf_counter() - t0
    if log_path is not None:
        t0 = time.perf_counter()
        # The log shows what trace.npz holds (float32 poses): the doubles' zero low bits compress,
        # 13.1 -> 8.9 MB of smoke's two logs.
        write_layer_log(log_path, trace.as_stored(), rates, print_path_xyz=ref.xyz_m, base_path_xyyaw=ref.base_xyyaw,
                        earlier_beads_xyz=[b.extruded_xyz() for b in earlier], base_size_m=base_size_m,
                        bead_width_m=bead_width_m, start_ns=start_ns, robot=robot)
        timings["write_mcap_s"] = time.perf_counter() - t0
    if commands_path is not None:
        t0 = time.perf_counter()
        write_commands_csv(commands_path, trace.t_s, trace.u_cmd)
        timings["write_csv_s"] = time.perf_counter() - t0
    return timings
