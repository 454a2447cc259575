"""The report's 3D view in headless Debian Chromium: it draws the bead and the design offline,
turns with the mouse, fetches nothing and logs no console error."""

from __future__ import annotations

import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "tests" / "unit" / "viz"))
CHROMIUM = Path("/usr/bin/chromium")


def test_the_3d_view_draws_and_turns_offline(tmp_path):
    from _reportviews import run_view, task_paths, task_view
    from playwright.sync_api import sync_playwright

    from armstone.viz.report_build import ReportSettings, build_report

    assert CHROMIUM.is_file(), "Debian's chromium is missing: scripts/setup.sh installs it for this test"
    paths = task_paths(2)
    runs = [run_view("hybrid", "external", paths, lag_s=0.2, noise_m=0.0005, seed=2, colour="#009E73")]
    settings = ReportSettings(title="t", dpi=40, closeup_size_m=0.1, closeup_layer=None, closeup_center_m=None,
                              disagree_pct=25.0, bin_s=5.0)
    res = build_report(runs, task_view(paths), [], tmp_path, settings, {})
    requests, problems = [], []
    with sync_playwright() as p:
        browser = p.chromium.launch(executable_path=str(CHROMIUM), args=[
            "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run", "--disable-background-networking",
            "--disable-component-update", "--disable-sync"])
        try:
            page = browser.new_page()
            page.on("request", lambda req: requests.append(req.url))
            page.on("console", lambda m: problems.append(f"{m.type}: {m.text}") if m.type in ("error", "warning") else None)
            page.on("pageerror", lambda e: problems.append(f"page error: {e}"))
            page.goto(res.html.as_uri())
            page.wait_for_load_state("networkidle")
            count = "() => { const c = document.getElementById('view3d'); const d = c.getContext('2d')" \
                    ".getImageData(0, 0, c.width, c.height).data; let n = 0; for (let i = 3; i < d.length; i += 4)" \
                    " if (d[i] > 0) n++; return [n, c.toDataURL()]; }"
            drawn, before = page.evaluate(count)
            assert page.evaluate("() => document.getElementById('view3d').dataset.lines") == str(2 + 2)
            page.locator("#view3d").scroll_into_view_if_needed()
            box = page.locator("#view3d").bounding_box()
            page.mouse.move(box["x"] + 200, box["y"] + 200)
            page.mouse.down()
            page.mouse.move(box["x"] + 400, box["y"] + 260, steps=5)
            page.mouse.up()
            after = page.evaluate("() => document.getElementById('view3d').toDataURL()")  # one readback only
            labels = page.eval_on_selector_all("#view3d-legend label", "els => els.map(e => e.textContent)")
        finally:
            browser.close()
    assert problems == []
    assert requests and all(u.startswith(("file://", "data:")) for u in requests), requests
    assert drawn > 2000  # the polylines are on the canvas
    assert after != before  # dragging turned the view
    assert labels == ["printed: hybrid / external", "design"]
