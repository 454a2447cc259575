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


def _row(layer, mode, loc="external", **m):
    base = {"ee_mean_mm": 5.0, "ee_std_mm": 1.0, "ee_max_mm": 10.0, "icp_mm": 1.0,
            "roll_mean_rad": 0.01, "pitch_mean_rad": 0.01, "base_lag_turns_mean_m": 0.01}
    return MeasuredLayer(f"{mode}-{loc}", layer, mode, loc, base | m)


def test_comparison_reports_the_difference_to_the_paper_in_percent():
    [row] = table1_comparison([_row(1, "hybrid", ee_mean_mm=6.75 * 1.5)])
    assert row["paper_mean_mm"] == 6.75
    assert row["diff_pct_mean_mm"] == pytest.approx(50.0)
    [odo] = table1_comparison([_row(1, "hybrid", "odometry")])
    assert "paper_mean_mm" not in odo  # Table I is OptiTrack only


def _status(findings, cid):
    return next(f for f in findings if f.id == cid).status


def test_claims_hold_fail_or_are_not_tested_on_the_numbers():
    good = [_row(1, "hybrid", ee_mean_mm=4.0), _row(1, "quadratic", ee_mean_mm=5.0),
            _row(1, "barrier", base_lag_turns_mean_m=0.05)]
    f = check_claims(good)
    assert _status(f, "hybrid_not_worse") == "holds"
    assert _status(f, "barrier_lags_on_turns") == "holds"
    assert _status(f, "icp_well_below_mean") == "holds"
    assert _status(f, "slam_bounded") == "not tested"
    assert _status(f, "roll_pitch") == "does not hold"  # 0.01 rad is three times below 0.03
    bad = [_row(1, "hybrid", ee_mean_mm=6.0), _row(1, "quadratic", ee_mean_mm=5.0),
           _row(1, "hybrid", "slam", ee_max_mm=150.0, icp_mm=4.0)]
    f = check_claims(bad)
    assert _status(f, "hybrid_not_worse") == "does not hold"
    assert _status(f, "slam_bounded") == "does not hold"
    assert "150.0 mm" in next(x for x in f if x.id == "slam_bounded").detail
    assert _status(check_claims([]), "icp_well_below_mean") == "not tested"


def test_a_claim_without_a_check_is_an_error():
    ref = paper_reference()
    ref["claims"].append({"id": "new_claim", "text": "", "source": ""})
    with pytest.raises(ValueError, match="new_claim"):
        check_claims([], ref)
    assert np.isfinite(paper_reference()["slam_ee_bound_m"]["value"])  # the cached copy is untouched
