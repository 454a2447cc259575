"""armstone.control: the whole-body MPC of the paper (Sec. III-B, IV-B), in numpy.

State ``x = (x, y, yaw, q_1 .. q_6)`` (base pose in the world; joint positions), input
``u = (v_x, v_y, omega, qd_1 .. qd_6)`` (base velocity in the base frame; joint velocities).
Cost: end-effector tracking (Eq. 3, Siciliano's quaternion error in the nozzle frame so the yaw
about the nozzle is free), ``u^T R u``, relaxed log barriers (Eq. 4) on joint positions and
velocities, and the base reference in one of three modes: ``quadratic`` (Eq. 6), ``barrier``
(Eq. 8, generalised to a region ``-r_minus <= e_b <= r_plus``) or ``hybrid`` (both). Solver:
real-time-iteration Gauss-Newton on the exact discrete model, the subproblem solved by one banded
Cholesky that also yields SLQ's time-varying feedback gains (:mod:`armstone.control.gauss_newton`).

How the simulator uses it::

    from armstone.control import MPCReference, MPCSettings, RobotLimits, WholeBodyMPC
    from armstone.robot.kinematics import WholeBodyKinematics

    mpc = WholeBodyMPC(WholeBodyKinematics.from_model(model), RobotLimits.from_model(model), settings)
    ref = MPCReference.from_arrays(task_t_s, task_xyz_m, task_quat_wxyz,      # the layer
                                   base.t_s, base.xyyaw,                      # BaseReference
                                   regions.t_s, region_frame="world",         # FeasibleRegions
                                   regions_r_minus=regions.r_minus, regions_r_plus=regions.r_plus)
    mpc.reset(t0, x0)                          # start of a layer: the next update is a cold start
    for each tick at 100 Hz:
        if it is an MPC tick (30 Hz):
            policy = mpc.update(t, x_est, ref)  # one warm-started solve; raises ControlDiverged
        u = policy.evaluate(t, x_est)           # (9,), feed-forward + feedback, clipped to limits
    policy.stats                                # SolveStats: solve_time_s, iterations, cost_terms,
                                                # barriers (values and margins at the current state)

Public API
----------
``WholeBodyMPC(kinematics, limits, settings)``
    ``.reset(t_s, x=None) -> None``; ``.update(t_s, x_est (9,), reference) -> Policy``.
``Policy``
    ``.evaluate(t_s, x (9,)) -> u (9,)``, ``.nominal_state(t_s) -> (9,)``, ``.feedforward(t_s)``,
    ``.t_start_s``, ``.t_end_s``, ``.stats``; arrays ``t_nodes_s (N+1,)``, ``x_nom (N+1, 9)``,
    ``u_ff (N, 9)``, ``K (N, 9, 9)``.
``SolveStats``
    ``t_s, solve_time_s, iterations, step_length, cost, predicted_decrease, cost_terms, barriers,
    ee_error_m, ee_error_max_m``.
``MPCReference.from_arrays(t_ee_s, ee_xyz_m, ee_quat_wxyz, t_base_s=None, base_xyyaw=None,
t_regions_s=None, regions_r=None, region_frame="world", regions_r_minus=None, regions_r_plus=None)``
    ``.sample(t_s (m,)) -> ReferenceSample``. The regions are symmetric (``regions_r``: ``|e| <= r``,
    Eq. 8) or two bounds (``-r_minus <= e <= r_plus`` per axis).
``MPCSettings``, ``RobotLimits`` (``RobotLimits.from_model(robot_model)``)
    ``MPCSettings.interval_lengths() -> (N,)``: the horizon's grid (first interval 1/30 s, the
    others growing geometrically to fill 4 s, by default).
    Plain dataclasses; ``MPCSettings`` defines each tunable once (default, unit, bounds, source), and
    the pipeline's ``mpc:`` block (``armstone.stages.mpc_config.MPCConfig``) is derived from it.
``ControlDiverged(t_s, what, detail)``
    ``what`` in ``{"state", "solve", "tracking"}``; an :class:`armstone.errors.ArmstoneError`.

The MPC against its own exact model (no plant) and the synthetic line, corner and zigzag segments
it is measured on are test helpers: ``tests/unit/control/control_loop.py`` and
``control_synthetic.py`` (``benchmarks/bench_mpc.py`` uses them too).
"""

from typing import Any

from armstone.control.errors import ControlDiverged
from armstone.control.settings import MPCSettings

__all__ = [
    "ControlDiverged",
    "MPCReference",
    "MPCSettings",
    "Policy",
    "ReferenceSample",
    "RobotLimits",
    "SolveStats",
    "WholeBodyMPC",
]


def __getattr__(name: str) -> Any:
    """The MPC's classes load on first use: the ``mpc:`` config block needs only the settings (no numpy)."""
    if name == "RobotLimits":
        from armstone.control.limits import RobotLimits

        return RobotLimits
    if name == "WholeBodyMPC":
        from armstone.control.mpc import WholeBodyMPC

        return WholeBodyMPC
    if name in ("Policy", "SolveStats"):
        from armstone.control import policy

        return getattr(policy, name)
    if name in ("MPCReference", "ReferenceSample"):
        from armstone.control import reference

        return getattr(reference, name)
    raise AttributeError(f"module 'armstone.control' has no attribute {name!r}")
