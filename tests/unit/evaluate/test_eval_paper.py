import re
from pathlib import Path

import numpy as np
import pytest

from armstone.evaluate.paper import MeasuredLayer, check_claims, paper_reference, table1_comparison

#: The paper's Table I, transcribed apart from the JSON the evaluation reads.
FACTS = Path(__file__).resolve().parents[3] / "docs" / "paper" / "table1.md"


def test_table1_has_the_papers_eleven_rows_with_every_column():
    rows = paper_reference()["table1"]["rows"]
    assert len(rows) == 11
    assert {(r["layer"], r["mode"]) for r in rows} >= {(1, "quadratic"), (3, "barrier"), (5, "hybrid")}
    for r in rows:
        assert set(r) == {"layer", "mode", "icp_mm", "mean_mm", "std_mm", "max_mm"}


def test_table1_matches_the_transcribed_table():
    label = {"C_b": "quadratic", "B_b": "barrier", "hybrid": "hybrid"}
    facts = {}
    for m in re.finditer(r"\| L(\d) (C_b|B_b|hybrid) \| ([\d.]+) \| ([\d.]+) \(([\d.]+)\) \| ([\d.]+) \|", FACTS.read_text()):
        facts[(int(m[1]), label[m[2]])] = tuple(float(m[k]) for k in range(3, 7))
    assert len(facts) == 11
    for r in paper_reference()["table1"]["rows"]:
        assert facts[(r["layer"], r["mode"])] == (r["icp_mm"], r["mean_mm"], r["std_mm"], r["max_mm"])


def _row(layer, mode, loc="external", seed=None, **m):
    base = {"ee_mean_mm": 5.0, "ee_std_mm": 1.0, "ee_max_mm": 10.0, "icp_mm": 1.0,
            "roll_mean_rad": 0.01, "pitch_mean_rad": 0.01, "base_lag_turns_mean_m": 0.01}
    return MeasuredLayer(f"{mode}-{loc}-{seed}", layer, mode, loc, base | m, seed)


def test_comparison_reports_the_difference_to_the_paper_in_percent():
    [row] = table1_comparison([_row(1, "hybrid", ee_mean_mm=6.75 * 1.5, ee_shift_mean_mm=2.0, ee_shift_s=0.2)])
    assert row["paper_mean_mm"] == 6.75
    assert row["diff_pct_mean_mm"] == pytest.approx(50.0)
    assert row["shift_mm"] == 2.0 and row["shift_s"] == 0.2 and "paper_shift_mm" not in row
    [odo] = table1_comparison([_row(1, "hybrid", "odometry")])
    assert "paper_mean_mm" not in odo  # Table I is OptiTrack only


def _status(findings, cid):
    return next(f for f in findings if f.id == cid).status


def _modes(seed, h, q, layer=1, **m):
    return [_row(layer, "hybrid", seed=seed, ee_mean_mm=h, **m), _row(layer, "quadratic", seed=seed, ee_mean_mm=q, **m)]


def test_hybrid_better_on_every_seed_holds_however_the_seeds_differ():
    # Paired by seed the hybrid is 0.05 mm better on both; the old every-with-every pairing
    # compared seed 1's hybrid (6.0) with seed 0's quadratic (4.05) and said "does not hold".
    rows = _modes(0, 4.0, 4.05) + _modes(1, 6.0, 6.05)
    f = next(x for x in check_claims(rows) if x.id == "hybrid_not_worse")
    assert f.status == "holds"
    assert f.numbers["n_seeds"] == 2 and f.numbers["mean"] == pytest.approx(-0.05)


def test_hybrid_verdict_is_inconclusive_on_spread_and_fails_beyond_the_band():
    assert _status(check_claims(_modes(0, 4.0, 5.0) + _modes(1, 6.0, 5.0)), "hybrid_not_worse") == "inconclusive"
    assert _status(check_claims(_modes(0, 4.0, 5.0)), "hybrid_not_worse") == "inconclusive"  # one seed
    worse = _modes(0, 5.5, 5.0) + _modes(1, 5.6, 5.0) + _modes(2, 5.4, 5.0)
    assert _status(check_claims(worse), "hybrid_not_worse") == "does not hold"
    # within the 0.1 mm band: worse by 0.02 mm everywhere still holds
    tiny = _modes(0, 5.02, 5.0) + _modes(1, 5.021, 5.0) + _modes(2, 5.019, 5.0)
    assert _status(check_claims(tiny), "hybrid_not_worse") == "holds"


def test_hybrid_pairs_layers_within_a_seed():
    rows = (_modes(0, 4.0, 4.5, layer=1) + _modes(0, 8.0, 8.5, layer=2)
            + _modes(1, 4.05, 4.5, layer=1) + _modes(1, 8.05, 8.5, layer=2))
    f = next(x for x in check_claims(rows) if x.id == "hybrid_not_worse")
    assert f.status == "holds" and f.numbers["mean"] == pytest.approx(-0.475)  # seeds -0.5, -0.45
    assert "L1, L2" in f.detail


def test_other_claims_are_decided_by_their_intervals():
    good = []
    for seed, lag in enumerate((0.05, 0.06, 0.055)):
        good += _modes(seed, 4.0, 5.0, roll_mean_rad=0.03, pitch_mean_rad=0.03 + 0.001 * seed)
        good.append(_row(1, "barrier", seed=seed, base_lag_turns_mean_m=lag))
    f = check_claims(good)
    assert _status(f, "hybrid_not_worse") == "holds"
    assert _status(f, "barrier_lags_on_turns") == "holds"
    assert _status(f, "icp_well_below_mean") == "holds"  # 1 / 4-5 mm
    assert _status(f, "slam_bounded") == "not tested"
    assert _status(f, "roll_pitch") == "holds"
    low = [_row(1, "hybrid", seed=s, roll_mean_rad=0.01, pitch_mean_rad=0.01 + 1e-4 * s) for s in range(3)]
    assert _status(check_claims(low), "roll_pitch") == "does not hold"  # 0.01 rad is three times below 0.03
    slam = [_row(1, "hybrid", "slam", seed=s, ee_max_mm=150.0 + s, icp_mm=4.0) for s in range(3)]
    f = check_claims(slam)
    assert _status(f, "slam_bounded") == "does not hold"
    assert "151.0 mm" in next(x for x in f if x.id == "slam_bounded").detail
    near = [_row(1, "hybrid", seed=s, icp_mm=r * 5.0) for s, r in enumerate((0.3, 0.7))]
    assert _status(check_claims(near), "icp_well_below_mean") == "inconclusive"
    assert _status(check_claims([]), "icp_well_below_mean") == "not tested"


def test_every_claim_threshold_states_its_source():
    for claim in paper_reference()["claims"]:
        for key in claim:
            if key in ("band_mm", "ratio_max", "tolerance_factor"):
                src = claim[{"band_mm": "band_source", "ratio_max": "ratio_source",
                             "tolerance_factor": "tolerance_source"}[key]]
                assert src.startswith(("Chosen here", "Sec.")), (claim["id"], src)


def test_a_claim_without_a_check_is_an_error():
    ref = paper_reference()
    ref["claims"].append({"id": "new_claim", "text": "", "source": ""})
    with pytest.raises(ValueError, match="new_claim"):
        check_claims([], ref)
    assert np.isfinite(paper_reference()["slam_ee_bound_m"]["value"])  # the cached copy is untouched
