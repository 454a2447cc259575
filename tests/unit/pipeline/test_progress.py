"""A progress bar can say which part is running (simulate: "layer 2/5")."""

from __future__ import annotations

import io


def test_a_renamed_bar_prints_its_new_name():
    from armstone.pipeline.progress import Progress, Reporter

    out = io.StringIO()
    reporter = Reporter(plain=True, stream=out)
    with Progress(reporter).task("simulated", total=10.0, unit="s") as bar:
        bar.describe("simulated, layer 2/5 (layer1)")
        bar.advance(4.0)
    assert "simulated, layer 2/5 (layer1): 4/10 s" in out.getvalue()
