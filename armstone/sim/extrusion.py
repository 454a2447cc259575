"""The extruder and the bead it lays: flow from a command through a dead time and a first-order lag,
bead width from the flow over the true nozzle speed.

The extruder does not move the robot, so it is simulated after the layer's closed loop, from the
trace, tick by tick in time order (:func:`extrude`). Its volumetric flow ``Q`` follows the command
``Q_cmd`` a dead time ``delay_s`` later (the start/stop delay: the melt takes that long to answer
the motor) through a first-order lag ``tau_s`` (the melt's compliance):

    tau dQ/dt + Q = Q_cmd(t - delay)

and the bead laid over a stretch of path is its volume over the stretch's length and the layer
height: ``w = (sum Q dt) / (h ds)``, on bins ``bin_m`` long along the true nozzle path (a nozzle
that stops lays a blob in one bin rather than dividing by a zero speed). The path is the true
nozzle's, smoothed over ``path_window_s`` (the bead's centreline: the tip's tick-by-tick jitter
does not lengthen the bead).

Four commands (``flow``); the three coupled ones (and the fixed one on a retimed layer) have a
feed-forward for the extruder, commanded a dead time ahead through the lag's exact inverse
(``Q_cmd = (y(t + delay + dt) - a y(t + delay)) / (1 - a)``, ``a = exp(-dt / tau)``, so the delivered
flow is the wanted ``y``; a negative command retracts, as a pressure advance does, and no material
flows back):

- ``fixed``: the design flow ``w0 h v0`` (bead width, layer height, the task's print speed) while
  the reference extrudes, as a printer with a constant extrusion rate does (no feed-forward); on a
  retimed layer (the trace's ``meta["retime"]``, :mod:`armstone.plan.retime`) ``y = w0 h v_ref``
  with ``v_ref`` the retimed reference's speed a dead time ahead, through the feed-forward below (the
  schedule is known in advance: a printer's planned feed with pressure advance);
- ``coupled``: ``y = w0 h v`` with ``v`` the nozzle speed a dead time ahead as a controller can know
  it: measured now (trailing averages of the true tip over ``path_window_s``, so it describes a
  moment ``path_window_s`` back), plus the change of the reference's speed from that moment to a
  dead time ahead (the schedule is known in advance; a stick-slip of the base is not);
- ``coupled_plan`` (the default): ``y = w0 h v`` with ``v`` the nozzle speed the MPC's policy in
  force at each tick plans a dead time ahead (and a tick later, for the lag's inverse), read in the
  loop (the trace's ``nozzle_speed_plan``, :mod:`armstone.control.planned_speed`): what the robot's
  controller can command, causally. It knows the corners and turns the MPC plans for, not what the
  plant does unannounced (a stick-slip of the base, the arm's jitter);
- ``coupled_ideal``: ``y = w0 h v`` with the true speed along the bead a dead time ahead, as if the
  controller knew it exactly (an oracle, the plan taken as exact): the best the coupling can do,
  not what prediction errors would leave.

Per layer (``bead_width_*``, mm, over the bins of the extruded path): mean, std, min, max, and the
shares of path more than ``tolerance`` under (``bead_under_share``) and over
(``bead_over_share``) the design width.
"""

from __future__ import annotations

import numpy as np

from armstone.sim.extruder_settings import ExtruderSettings


def _moving_average(x: np.ndarray, n: int) -> np.ndarray:
    if n <= 1:
        return x.copy()
    k = np.ones(n) / n
    pad = np.pad(x, (n // 2, n - 1 - n // 2), mode="edge")
    return np.convolve(pad, k, mode="valid")


def _trailing_average(x: np.ndarray, n: int) -> np.ndarray:
    """Mean of the last ``n`` samples at each sample (fewer at the start): causal."""
    c = np.cumsum(np.concatenate([[0.0], x]))
    k = np.arange(1, len(x) + 1)
    lo = np.maximum(k - n, 0)
    return (c[k] - c[lo]) / (k - lo)


def _shift(x: np.ndarray, ticks: int) -> np.ndarray:
    """``x`` read ``ticks`` later (held at the end)."""
    if ticks <= 0:
        return x.copy()
    return np.concatenate([x[ticks:], np.full(min(ticks, len(x)), x[-1])])[: len(x)]


def _earlier(x: np.ndarray, ticks: int) -> np.ndarray:
    """``x`` read ``ticks`` earlier (held at the start)."""
    if ticks <= 0:
        return x.copy()
    return np.concatenate([np.full(min(ticks, len(x)), x[0]), x[: max(len(x) - ticks, 0)]])


def flow_command(t_s: np.ndarray, extruding: np.ndarray, s: ExtruderSettings, width_m: float, height_m: float,
                 design_speed_mps: float, speed_mps: np.ndarray | None = None, measured_mps: np.ndarray | None = None,
                 measured_lag_ticks: int = 0, reference_mps: np.ndarray | None = None,
                 plan_mps: np.ndarray | None = None, scheduled_mps: np.ndarray | None = None) -> np.ndarray:
    """The flow command at each tick, m^3/s (shape as ``t_s``).

    ``scheduled_mps``: the reference's own speed at each tick, given when the layer was retimed
    (:mod:`armstone.plan.retime`): the ``fixed`` flow then follows it (the design width times the
    layer height times the planned speed) with the coupled flows' feed-forward, the schedule being
    known in advance (what a printer's pressure advance does for its planned feed), instead of the
    design rate.

    ``speed_mps``: the nozzle's true speed along the bead (``coupled_ideal``); ``measured_mps``: what
    the controller measures of it at each tick, describing the moment ``measured_lag_ticks`` earlier,
    and ``reference_mps``: the reference's speed (``coupled``); ``plan_mps`` (n, 2): the speed the
    plan in force at each tick predicts a dead time ahead and a tick after that (``coupled_plan``).
    """
    dt = float(np.median(np.diff(t_s))) if len(t_s) > 1 else 0.01
    area = width_m * height_m
    if s.flow == "fixed" and scheduled_mps is None:
        return np.where(extruding, area * design_speed_mps, 0.0)
    d = int(round(s.delay_s / dt))
    alpha = float(np.exp(-dt / s.tau_s))
    if s.flow == "fixed":  # a retimed schedule: known in advance, commanded a dead time ahead
        now = area * _shift(np.where(extruding, scheduled_mps, 0.0), d)
        nxt = _shift(now, 1)
    elif s.flow == "coupled_plan":
        if plan_mps is None or not np.isfinite(plan_mps).any():
            raise ValueError("flow 'coupled_plan' needs the planned nozzle speed, and the trace records none "
                             "(simulated before simulate version 10, or without the MPC): use another flow")
        v = np.nan_to_num(np.asarray(plan_mps, dtype=np.float64))
        now = area * np.where(_shift(extruding.astype(float), d) > 0.5, v[:, 0], 0.0)
        nxt = area * np.where(_shift(extruding.astype(float), d + 1) > 0.5, v[:, 1], 0.0)
    elif s.flow == "coupled_ideal":
        now = area * _shift(np.where(extruding, speed_mps, 0.0), d)  # the flow wanted a dead time ahead
        nxt = _shift(now, 1)
    else:  # the speed a dead time ahead: measured now, plus the change the reference schedules meanwhile
        base = measured_mps - _earlier(reference_mps, measured_lag_ticks)
        now = area * np.where(_shift(extruding.astype(float), d) > 0.5, base + _shift(reference_mps, d), 0.0)
        nxt = area * np.where(_shift(extruding.astype(float), d + 1) > 0.5, base + _shift(reference_mps, d + 1), 0.0)
    # the lag's exact inverse for a command held over each tick: the flow reaches what is wanted;
    # negative: the motor retracts to take pressure off (what a pressure advance does)
    return (nxt - alpha * now) / (1.0 - alpha)


def extrude(t_s: np.ndarray, q_cmd: np.ndarray, s: ExtruderSettings) -> np.ndarray:
    """The flow the extruder delivers, m^3/s: ``q_cmd`` a dead time late through the lag (exact
    discretisation of the lag for a command held over each tick); the lag's state is the melt's
    pressure, which a negative command (retraction) lowers, and no material flows back in."""
    dt = float(np.median(np.diff(t_s))) if len(t_s) > 1 else 0.01
    d = int(round(s.delay_s / dt))
    late = np.concatenate([np.zeros(min(d, len(q_cmd))), q_cmd[: max(len(q_cmd) - d, 0)]])
    alpha = float(np.exp(-dt / s.tau_s))
    out = np.empty(len(late))
    q = 0.0
    for k in range(len(late)):
        out[k] = q
        q = alpha * q + (1.0 - alpha) * late[k]
    return np.maximum(out, 0.0)


def bead_widths(xy_m: np.ndarray, q: np.ndarray, dt_s: float, height_m: float, bin_m: float) -> np.ndarray:
    """Bead width on path bins: the volume laid while the nozzle crossed each bin over its length
    and the layer height, m. Each tick's volume ``q dt`` is spread evenly over the path the tick
    covered (a tick at rest puts it where the nozzle stands). Bins beyond the last whole one are
    dropped. Returns shape (bins,)."""
    step = np.linalg.norm(np.diff(xy_m, axis=0), axis=1)
    s = np.concatenate([[0.0], np.cumsum(step)])
    n = int(s[-1] // bin_m)
    if n == 0:
        return np.zeros(0)
    V = np.concatenate([[0.0], np.cumsum(q[:-1] * dt_s)])  # volume laid by the time the nozzle is at s
    edges = np.arange(n + 1) * bin_m
    # the volume laid up to each edge: at an edge where the nozzle rested, all it laid there counts before it
    at = np.searchsorted(s, edges, side="right") - 1
    at = np.clip(at, 0, len(s) - 2)
    f = np.where(step[at] > 0, (edges - s[at]) / np.where(step[at] > 0, step[at], 1.0), 1.0)
    V_edge = V[at] + np.clip(f, 0.0, 1.0) * (V[at + 1] - V[at])
    return np.diff(V_edge) / (height_m * bin_m)


def bead_width_metrics(trace, s: ExtruderSettings, width_m: float, height_m: float,
                       design_speed_mps: float) -> dict[str, float]:
    """The layer's bead-width figures (see the module docstring), mm and shares.

    Bins are taken over the stretches the reference extrudes (each stretch on its own, its partial
    last bin dropped) and kept where the extruder laid anything or was meant to.
    """
    keys = ("bead_width_mean_mm", "bead_width_std_mm", "bead_width_min_mm", "bead_width_max_mm",
            "bead_under_share", "bead_over_share")
    if len(trace) < 2:
        return {k: float("nan") for k in keys}
    t = trace.t_s
    dt = float(np.median(np.diff(t)))
    n = max(int(round(s.path_window_s / dt)), 1)
    xy = np.column_stack([_moving_average(trace.ee_true[:, 0], n), _moving_average(trace.ee_true[:, 1], n)])
    step = np.concatenate([[0.0], np.linalg.norm(np.diff(xy, axis=0), axis=1) / dt])
    speed = _moving_average(step, n)  # what the ideal feed-forward differentiates: smooth over the window too
    # the controller's measurement: trailing averages only, so it describes the moment (n - 1) ticks back
    causal = np.column_stack([_trailing_average(trace.ee_true[:, 0], n), _trailing_average(trace.ee_true[:, 1], n)])
    measured = _trailing_average(np.concatenate([[0.0], np.linalg.norm(np.diff(causal, axis=0), axis=1) / dt]), n)
    ref_speed = np.concatenate([[0.0], np.diff(trace.s_m) / dt])
    retimed = "retime" in getattr(trace, "meta", {})  # the fixed flow follows the retimed schedule
    q_cmd = flow_command(t, trace.extruding, s, width_m, height_m, design_speed_mps, speed_mps=speed,
                         measured_mps=measured, measured_lag_ticks=n - 1, reference_mps=ref_speed,
                         plan_mps=getattr(trace, "nozzle_speed_plan", None),
                         scheduled_mps=np.concatenate([ref_speed[1:2], ref_speed[1:]]) if retimed else None)
    q = extrude(t, q_cmd, s)
    ext = trace.extruding
    edges = np.flatnonzero(np.diff(np.concatenate([[0], ext.astype(np.int8), [0]])))
    widths = [bead_widths(xy[a:b + 1], q[a:b + 1], dt, height_m, s.bin_m) for a, b in zip(edges[::2], edges[1::2])]
    w = np.concatenate(widths) if widths else np.zeros(0)
    if len(w) == 0:
        return {k: float("nan") for k in keys}
    rel = w / width_m - 1.0
    return {
        "bead_width_mean_mm": float(np.mean(w) * 1e3),
        "bead_width_std_mm": float(np.std(w) * 1e3),
        "bead_width_min_mm": float(np.min(w) * 1e3),
        "bead_width_max_mm": float(np.max(w) * 1e3),
        "bead_under_share": float(np.mean(rel < -s.tolerance)),
        "bead_over_share": float(np.mean(rel > s.tolerance)),
    }
