"""A layer's run description: what simulate writes in the trace's meta is what evaluate reads."""

from __future__ import annotations

import pytest

from armstone.errors import ArtifactContentError
from armstone.sim.layer_run import loop_delays_ms
from armstone.sim.run_labels import RUN_META_KEYS, RunLabels, run_meta

TICKS = {"arm_measurement": 1, "base_measurement": 2, "compute": 3, "arm_actuation": 1, "base_actuation": 2}


def _meta(**kw):
    meta = run_meta("hybrid", "slam", 4, "reference", ["slip", "jitter"], "predict")
    return {**meta, "dt_s": 0.01, "delay_ticks": TICKS, **kw}


def test_what_is_written_is_read() -> None:
    assert set(run_meta("barrier", "external", 0, "world", [], "none")) == set(RUN_META_KEYS)
    labels = RunLabels.of_trace(_meta())
    assert labels.as_dict() == {"mode": "hybrid", "localisation": "slam", "error_sources": ["jitter", "slip"],
                                "region_frame": "reference", "delay": "arm 50 ms, base 70 ms, predict"}


def test_a_measured_compute_delay_is_labelled_so() -> None:
    meta = _meta(delay_ticks={**TICKS, "compute": "measured"}, compute_ticks_median=2.5)
    assert RunLabels.of_trace(meta).delay == "arm 20 ms, base 40 ms + measured compute, predict"
    assert loop_delays_ms(meta["delay_ticks"], meta) == (45.0, 65.0)
    assert loop_delays_ms(TICKS, meta) == (50.0, 70.0)


@pytest.mark.parametrize("key", ["mode", "localisation", "region_frame", "error_sources", "delay_compensation"])
def test_a_missing_entry_is_an_error_naming_the_trace(key: str, tmp_path) -> None:
    meta = _meta()
    del meta[key]
    with pytest.raises(ArtifactContentError, match=f"meta.{key}") as err:
        RunLabels.of_trace(meta, tmp_path / "layer2" / "trace.npz")
    assert "layer2" in str(err.value)
