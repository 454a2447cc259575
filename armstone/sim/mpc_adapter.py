"""The whole-body MPC (:mod:`armstone.control`) as the closed loop's controller.

The loop asks a controller for ``reset``, ``update(t, x) -> policy`` and the last solve's
statistics; :class:`MPCController` binds the layer's :class:`~armstone.control.reference.MPCReference`
to a :class:`~armstone.control.mpc.WholeBodyMPC` and reads its ``SolveStats``.

With a :class:`~armstone.control.delay.DelayPredictor` (``delay_compensation: predict``) the
controller is the runtime a real robot runs (OCS2's MRT): each update predicts the state at the
tick the new policy's first command will act (compute delay plus the shorter actuation delay),
replaying the commands already sent, and solves from there; the policy it returns evaluates the
solution where each command acts (:class:`~armstone.control.delay.DelayCompensatedPolicy`).
Without one (``none``) it solves from what it reads, as if nothing were late.
"""

from __future__ import annotations

import numpy as np

#: Barrier values recorded per solve (the MPC's ``SolveStats.barriers`` keys; NaN when absent).
BARRIER_NAMES: tuple[str, ...] = (
    "joint_position",
    "joint_velocity",
    "base_region",
    "joint_position_margin_rad",
    "joint_velocity_margin_radps",
    "base_region_margin",
    "print_clearance",
    "print_clearance_margin_m",
)


class MPCController:
    """Adapter of a ``WholeBodyMPC`` and its reference to :class:`armstone.sim.loop.ClosedLoopController`.

    Parameters
    ----------
    mpc : armstone.control.mpc.WholeBodyMPC
    reference : armstone.control.reference.MPCReference
    barrier_names : tuple of str
    predictor : armstone.control.delay.DelayPredictor, optional
        Compensate the loop's delays as it describes them; None: no compensation.
    compute_from_solve_time : bool
        The compute delay the prediction assumes is the last solve's wall time (rounded up to a
        tick), as the loop then applies it; otherwise ``predictor.latency.compute``.
    planned_speed : armstone.control.planned_speed.PlannedNozzleSpeed, optional
        The nozzle speed the policy in force plans ahead, recorded by the loop each tick
        (:meth:`planned_nozzle_speed`; the extruder's ``coupled_plan`` flow reads it); None: not recorded.
    """

    def __init__(self, mpc, reference, barrier_names: tuple[str, ...] = BARRIER_NAMES, predictor=None,
                 compute_from_solve_time: bool = False, planned_speed=None) -> None:
        self.mpc = mpc
        if planned_speed is not None:
            self.planned_nozzle_speed = planned_speed  # policy, t -> speeds (the loop records them)
        self.reference = reference
        self.barrier_names = barrier_names
        self.predictor = predictor
        self.compute_from_solve_time = compute_from_solve_time
        self._policy = None

    def reset(self, t: float, x: np.ndarray) -> None:
        self.mpc.reset(t, x)
        self._policy = None
        if self.predictor is not None:
            self.predictor.reset(t)

    def update(self, t: float, x: np.ndarray):
        p = self.predictor
        if p is None:
            self._policy = self.mpc.update(t, x, self.reference)
            return self._policy
        from armstone.control.delay import DelayCompensatedPolicy
        from armstone.control.latency import ticks_of

        lat = p.latency
        k = p.tick(t)
        active = p.active
        # The layer's first policy acts at once (the loop waits for it); later ones a compute delay on.
        k0 = k + (p.compute_ticks if active is not None else 0) + min(lat.arm_actuation, lat.base_actuation)
        x0 = p.predict_from(k, x, k0, active)
        inner = self.mpc.update(p.time(k0), x0, self.reference)
        if self.compute_from_solve_time:
            p.compute_ticks = ticks_of(inner.stats.solve_time_s, lat.dt_s)
        self._policy = DelayCompensatedPolicy(inner, p)
        return self._policy

    def last_iterations(self) -> int:
        return int(self._policy.stats.iterations) if self._policy is not None else 0

    def last_barrier(self) -> np.ndarray:
        if self._policy is None:
            return np.full(len(self.barrier_names), np.nan)
        b = self._policy.stats.barriers
        return np.array([float(b.get(n, np.nan)) for n in self.barrier_names])


def mpc_controller_for_layer(model, settings, ref, region_frame: str = "world", latency=None,
                             base_rate_hz: float | None = None, compute_from_solve_time: bool = False,
                             planned_speed_ahead_s: float | None = None) -> MPCController:
    """A fresh whole-body MPC on ``model`` tracking one layer.

    Parameters
    ----------
    model : armstone.robot.RobotModel
    settings : armstone.control.settings.MPCSettings
        ``settings.delay_compensation`` chooses whether the delays are compensated.
    ref : armstone.sim.session.LayerReference
        Its ``print_heights`` (or None) is the printed structure the MPC's clearance term keeps off.
    region_frame : {"world", "reference"}
        Frame of the regions' x and y bounds.
    latency : armstone.control.delay.LoopLatency, optional
        The delays the controller assumes (the plant's, as configured); none when omitted.
    base_rate_hz : float, optional
        Rate at which the base controller samples its command (see ``DelayPredictor``).
    compute_from_solve_time : bool
        See :class:`MPCController`.
    planned_speed_ahead_s : float, optional
        Record the nozzle speed the plan in force predicts this far ahead and a tick later
        (the extruder's dead time: the trace's ``nozzle_speed_plan``); needs ``latency`` (its tick).
    """
    from armstone.control.mpc import WholeBodyMPC
    from armstone.control.reference import MPCReference
    from armstone.control.limits import RobotLimits
    from armstone.robot.kinematics import WholeBodyKinematics

    mpc = WholeBodyMPC(WholeBodyKinematics.from_model(model), RobotLimits.from_model(model), settings,
                       print_heights=ref.print_heights)
    reference = MPCReference.from_arrays(
        ref.t_s, ref.xyz_m, ref.quat_wxyz, ref.base_t_s, ref.base_xyyaw, ref.region_t_s,
        region_frame=region_frame, regions_r_minus=ref.region_r_minus, regions_r_plus=ref.region_r_plus,
    )
    predictor = None
    if latency is not None and settings.delay_compensation == "predict":
        from armstone.control.delay import DelayPredictor

        predictor = DelayPredictor(latency, model.n_joints, base_rate_hz, compiled=settings.kernels == "numba")
    planned = None
    if planned_speed_ahead_s is not None:
        from armstone.control.planned_speed import PlannedNozzleSpeed

        if latency is None:
            raise ValueError("planned_speed_ahead_s needs the loop's latency (its tick)")
        dt = latency.dt_s
        planned = PlannedNozzleSpeed(mpc.kin, (planned_speed_ahead_s, planned_speed_ahead_s + dt), dt,
                                     compiled=settings.kernels == "numba")
    return MPCController(mpc, reference, predictor=predictor, compute_from_solve_time=compute_from_solve_time,
                         planned_speed=planned)
