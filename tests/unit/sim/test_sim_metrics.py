"""Layer metrics from a trace with known errors."""

from __future__ import annotations

import numpy as np
import pytest
from test_sim_trace import random_trace

from armstone.sim.metrics import layer_metrics


def test_figures_match_their_definitions():
    rng = np.random.default_rng(0)
    tr = random_trace(rng, n=400)
    tr.extruding[:] = True
    tr.extruding[:50] = False  # travel: not part of the printed path
    off = rng.normal(size=(400, 3)) * 1e-3
    tr.ee_true[:, :3] = tr.ee_ref[:, :3] + off
    tr.meta["wall_time_s"] = 0.5
    tr.meta["cpu_time_s"] = 0.25
    lo, hi = np.full(6, -10.0), np.full(6, 10.0)
    m = layer_metrics(tr, lo, hi, contact_counts=np.array([0, 0, 3, 0]))
    e = np.linalg.norm(off[50:], axis=1) * 1e3
    assert m["ee_mean_mm"] == pytest.approx(e.mean()) and m["ee_max_mm"] == pytest.approx(e.max())
    assert m["ee_std_mm"] == pytest.approx(e.std())
    assert m["outside_region_share"] == pytest.approx(tr.outside_region().mean())
    solves = tr.solve_time_s[tr.mpc_update]
    assert m["solve_time_median_ms"] == pytest.approx(np.median(solves) * 1e3)
    assert m["solve_time_p99_ms"] == pytest.approx(np.percentile(solves, 99) * 1e3)
    assert m["realtime_factor"] == pytest.approx(tr.duration_s / 0.5)
    assert m["cpu_s"] == 0.25 and m["realtime_factor_cpu"] == pytest.approx(tr.duration_s / 0.25)
    assert m["q_limit_margin_min_rad"] == pytest.approx(np.min(10.0 - np.abs(tr.q)))
    assert m["base_contact_share"] == 0.25 and m["base_contact_max_points"] == 3.0
