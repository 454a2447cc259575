"""The extruder model and the bead width it lays (armstone.sim.extrusion)."""

from __future__ import annotations

from dataclasses import dataclass, field, replace

import numpy as np
import pytest

from armstone.sim.extruder_settings import ExtruderSettings
from armstone.sim.extrusion import bead_width_metrics, bead_widths, extrude, flow_command

W, H, V0, DT = 0.006, 0.006, 0.03, 0.01


@dataclass
class _Trace:
    t_s: np.ndarray
    ee_true: np.ndarray
    extruding: np.ndarray
    s_m: np.ndarray
    nozzle_speed_plan: np.ndarray | None = None
    meta: dict = field(default_factory=dict)

    def __len__(self) -> int:
        return len(self.t_s)


def _trace(speed: np.ndarray, extruding: np.ndarray | None = None) -> _Trace:
    """A straight path whose nozzle moves at ``speed``; the reference at the design speed."""
    t = np.arange(len(speed)) * DT
    x = np.concatenate([[0.0], np.cumsum(speed[:-1] * DT)])
    ee = np.zeros((len(t), 7))
    ee[:, 0] = x
    return _Trace(t, ee, np.ones(len(t), bool) if extruding is None else extruding, V0 * t)


def test_the_flow_answers_a_step_a_dead_time_late_through_the_lag():
    s = ExtruderSettings(tau_s=0.3, delay_s=0.1)
    t = np.arange(0, 3.0, DT)
    q = extrude(t, np.ones(len(t)), s)
    assert np.all(q[t < 0.1 + DT / 2] == 0)
    after = t - 0.1 - DT
    np.testing.assert_allclose(q[after >= 0], 1 - np.exp(-(after[after >= 0] + DT) / 0.3), atol=1e-9)


def test_bins_hold_the_volume_laid_over_them():
    speed = np.full(1000, V0)
    q = np.full(1000, W * H * V0)
    w = bead_widths(np.column_stack([np.cumsum(speed) * DT, np.zeros(1000)]), q, DT, H, 0.0025)
    np.testing.assert_allclose(w, W, rtol=1e-9)
    w = bead_widths(np.column_stack([np.cumsum(speed) * DT, np.zeros(1000)]), 0.5 * q, DT, H, 0.0025)
    np.testing.assert_allclose(w, 0.5 * W, rtol=1e-9)


def test_coupled_flow_follows_the_nozzle_and_fixed_flow_does_not():
    """Stick-slip: the nozzle's speed swings about the design speed. A fixed flow lays a bead whose
    width swings inversely. The ideal coupling (the future speed known) lays nearly the design width
    whether the swing is slow or fast; the measured coupling follows a slow swing (6 s) but not a
    fast one (1.5 s), where its measurement lag and the dead time put the flow out of phase."""
    t = np.arange(0, 30.0, DT)
    std = {}
    for period, amp in ((6.0, 0.5), (1.5, 0.7)):
        tr = _trace(V0 * (1.0 + amp * np.sin(2 * np.pi * t / period)))
        m = {f: bead_width_metrics(tr, ExtruderSettings(flow=f), W, H, V0) for f in ("fixed", "coupled", "coupled_ideal")}
        std[period] = {f: v["bead_width_std_mm"] for f, v in m.items()}
        assert m["fixed"]["bead_over_share"] > 0.1 and m["fixed"]["bead_under_share"] > 0.1
        assert m["coupled_ideal"]["bead_width_mean_mm"] == pytest.approx(W * 1e3, rel=0.05)
        assert std[period]["coupled_ideal"] < 0.5 * std[period]["fixed"]
    assert std[6.0]["coupled"] < 0.75 * std[6.0]["fixed"]
    assert std[1.5]["coupled"] > std[1.5]["coupled_ideal"]


def _planned(speed: np.ndarray, ahead_s: float = 0.1) -> np.ndarray:
    """What the plan in force records each tick: ``speed`` a dead time ahead and a tick later."""
    d = int(round(ahead_s / DT))
    ahead = np.concatenate([speed[d:], np.full(d + 1, speed[-1])])
    return np.column_stack([ahead[:len(speed)], ahead[1:len(speed) + 1]])


def test_the_planned_flow_follows_a_corner_the_plan_slows_for_and_not_a_slip_it_cannot_know():
    """A corner: the MPC plans the nozzle down to 30 % of the print speed for 1.2 s, and the nozzle
    does so; the flow from the plan lays the design width through it as the oracle does. A stick-slip:
    the plan expects the print speed throughout (nothing in it knows the base will stick), so the
    flow from the plan is the fixed flow and no better; only the oracle follows it."""
    t = np.arange(0, 30.0, DT)
    phase = np.mod(t, 4.0)
    dip = np.where((phase > 1.0) & (phase < 2.2), 0.5 * (1 - np.cos(2 * np.pi * (phase - 1.0) / 1.2)), 0.0)
    corner = V0 * (1.0 - 0.7 * dip)
    tr = _trace(corner)
    tr.nozzle_speed_plan = _planned(corner)
    std = {f: bead_width_metrics(tr, ExtruderSettings(flow=f), W, H, V0)["bead_width_std_mm"]
           for f in ("fixed", "coupled_plan", "coupled_ideal")}
    assert std["coupled_plan"] < 0.5 * std["fixed"]
    assert std["coupled_plan"] < 1.5 * std["coupled_ideal"] + 0.02
    # the plan read exactly the extruder's dead time (0.1 s) ahead lays the most even bead: read
    # nearer (0: the planned speed now) or further ahead, the flow answers early or late
    off = {a: bead_width_metrics(replace(tr, nozzle_speed_plan=_planned(corner, a)),
                                 ExtruderSettings(flow="coupled_plan"), W, H, V0)["bead_width_std_mm"]
           for a in (0.0, 0.05, 0.15, 0.2)}
    assert min(off.values()) > std["coupled_plan"] and off[0.0] > 1.25 * std["coupled_plan"]

    slip = V0 * (1.0 + 0.5 * np.sin(2 * np.pi * t / 1.5))
    tr = _trace(slip)
    tr.nozzle_speed_plan = _planned(np.full(len(t), V0))
    std = {f: bead_width_metrics(tr, ExtruderSettings(flow=f), W, H, V0)["bead_width_std_mm"]
           for f in ("fixed", "coupled_plan", "coupled_ideal")}
    assert std["coupled_plan"] > 0.9 * std["fixed"]
    assert std["coupled_ideal"] < 0.5 * std["fixed"]


def test_the_planned_flow_needs_a_recorded_plan():
    tr = _trace(np.full(300, V0))
    with pytest.raises(ValueError, match="planned nozzle speed"):
        bead_width_metrics(tr, ExtruderSettings(flow="coupled_plan"), W, H, V0)
    tr.nozzle_speed_plan = np.full((300, 2), np.nan)
    with pytest.raises(ValueError, match="planned nozzle speed"):
        bead_width_metrics(tr, ExtruderSettings(flow="coupled_plan"), W, H, V0)


def test_flow_stops_where_the_reference_stops_extruding():
    ext = np.ones(600, bool)
    ext[300:] = False
    t = np.arange(600) * DT
    v = np.full(600, V0)
    q = {f: extrude(t, flow_command(t, ext, ExtruderSettings(flow=f), W, H, V0, speed_mps=v, measured_mps=v,
                                    measured_lag_ticks=9, reference_mps=v), ExtruderSettings(flow=f))
         for f in ("coupled", "fixed")}
    assert q["coupled"][250] == pytest.approx(W * H * V0, rel=1e-3)  # past the start-up (the first command starts it)
    # commanded a dead time ahead, the coupled flow starts falling where the path stops; the
    # fixed one a dead time later (neither can stop at once: the extruder does not pull back)
    assert q["coupled"][301] < 0.99 * W * H * V0 and q["fixed"][305] == pytest.approx(W * H * V0, rel=1e-3)
    assert np.all(q["coupled"][301:] <= q["fixed"][301:])


def test_settings_refuse_an_unknown_flow():
    with pytest.raises(ValueError, match="flow"):
        replace(ExtruderSettings(), flow="pulsed")


def test_on_a_retimed_layer_the_fixed_flow_follows_the_schedule():
    """A reference retimed to slow to a third of the design speed for 2 s (a corner), the nozzle on it:
    at the design rate the fixed flow lays three times the width there; following the schedule, with
    the schedule known in advance, it lays the design width throughout. Without the trace's
    ``meta["retime"]`` the same trace is laid at the design rate (the default, unchanged)."""
    t = np.arange(0, 12.0, DT)
    speed = V0 * (1.0 - (2.0 / 3.0) * ((t > 5.0) & (t < 7.0)))
    speed = np.convolve(np.pad(speed, 25, mode="edge"), np.ones(51) / 51, mode="valid")  # a 0.5 s ramp
    tr = _trace(speed)
    tr.s_m = np.concatenate([[0.0], np.cumsum(speed[:-1] * DT)])  # the reference is the retimed one
    fixed = ExtruderSettings(flow="fixed")
    constant = bead_width_metrics(tr, fixed, W, H, V0)
    # the slowed stretch is 2 cm of the 32 cm path, with its ramps about a tenth
    assert constant["bead_width_max_mm"] > 2.5 * W * 1e3 and constant["bead_over_share"] > 0.06
    tr.meta = {"retime": {"lateral_accel_mps2": 0.05}}
    sched = bead_width_metrics(tr, fixed, W, H, V0)
    ideal = bead_width_metrics(tr, ExtruderSettings(flow="coupled_ideal"), W, H, V0)
    # the nozzle is on the reference: the schedule is the true speed, and the fixed flow lays as the oracle
    # (but for the first dead time, when no flow has arrived yet)
    assert sched["bead_width_std_mm"] == pytest.approx(ideal["bead_width_std_mm"], rel=0.05)
    assert sched["bead_width_std_mm"] < 0.35 * constant["bead_width_std_mm"]
    assert sched["bead_over_share"] == 0.0 and sched["bead_under_share"] == pytest.approx(ideal["bead_under_share"])
