import numpy as np

from armstone.sim.metrics import branch_metrics


def test_branch_metrics_count_the_share_in_the_start_class_and_the_switches():
    m = branch_metrics(np.array([0, 0, 0, 4, 4, 0, 0, 0]))
    assert m == {"branch_start": 0.0, "branch_share": 0.75, "branch_switches": 2.0}
    assert branch_metrics(np.array([2, 2]))["branch_switches"] == 0.0
    assert np.isnan(branch_metrics(np.zeros(0, int))["branch_share"])
