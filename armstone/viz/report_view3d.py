"""An interactive 3D view of the printed bead against the design, inside the report page.

One ``<canvas>`` and a small inline script (no library, nothing fetched): drag to turn the print
around, the wheel (or the buttons) to zoom, double-click to reset. The data are polylines in the
page itself: each layer's designed path at its nozzle height (grey), and each run's executed path
(the bead, in the run's colour), decimated to ``max_points`` a polyline and rounded to 0.1 mm, so
the same views give the same bytes.
"""

from __future__ import annotations

import json
from collections.abc import Sequence

import numpy as np

from armstone.viz.report_data import RunView, TaskView

_SCRIPT = """
(function () {
  var data = JSON.parse(document.getElementById("view3d-data").textContent);
  var canvas = document.getElementById("view3d");
  var ctx = canvas.getContext("2d");
  var lo = [Infinity, Infinity, Infinity], hi = [-Infinity, -Infinity, -Infinity];
  data.lines.forEach(function (l) { l.p.forEach(function (p) {
    for (var i = 0; i < 3; i++) { lo[i] = Math.min(lo[i], p[i]); hi[i] = Math.max(hi[i], p[i]); } }); });
  var c = [0, 1, 2].map(function (i) { return (lo[i] + hi[i]) / 2; });
  var span = Math.max(hi[0] - lo[0], hi[1] - lo[1], (hi[2] - lo[2]) * 4, 1e-3);
  var state = {yaw: -0.6, pitch: 0.9, zoom: 1.0, zscale: 4.0};
  var shown = data.lines.map(function () { return true; });
  function draw() {
    var w = canvas.width, h = canvas.height, s = state.zoom * 0.9 * Math.min(w, h) / span;
    ctx.clearRect(0, 0, w, h);
    var cy = Math.cos(state.yaw), sy = Math.sin(state.yaw), cp = Math.cos(state.pitch), sp = Math.sin(state.pitch);
    data.lines.forEach(function (l, k) {
      if (!shown[k]) return;
      ctx.beginPath();
      ctx.strokeStyle = l.colour;
      ctx.lineWidth = l.width;
      ctx.setLineDash(l.dash ? [4, 3] : []);
      l.p.forEach(function (p, i) {
        var x = p[0] - c[0], y = p[1] - c[1], z = (p[2] - c[2]) * state.zscale;
        var xr = cy * x - sy * y, yr = sy * x + cy * y;
        var u = w / 2 + s * xr, v = h / 2 - s * (cp * z - sp * yr);
        if (i === 0) ctx.moveTo(u, v); else ctx.lineTo(u, v);
      });
      ctx.stroke();
    });
  }
  var drag = null;
  canvas.addEventListener("mousedown", function (e) { drag = [e.clientX, e.clientY]; });
  window.addEventListener("mouseup", function () { drag = null; });
  window.addEventListener("mousemove", function (e) {
    if (!drag) return;
    state.yaw += (e.clientX - drag[0]) * 0.01;
    state.pitch = Math.max(-1.55, Math.min(1.55, state.pitch + (e.clientY - drag[1]) * 0.01));
    drag = [e.clientX, e.clientY];
    draw();
  });
  canvas.addEventListener("wheel", function (e) {
    e.preventDefault();
    state.zoom *= e.deltaY < 0 ? 1.15 : 1 / 1.15;
    draw();
  }, {passive: false});
  canvas.addEventListener("dblclick", function () { state.yaw = -0.6; state.pitch = 0.9; state.zoom = 1.0; draw(); });
  document.getElementById("view3d-in").addEventListener("click", function () { state.zoom *= 1.3; draw(); });
  document.getElementById("view3d-out").addEventListener("click", function () { state.zoom /= 1.3; draw(); });
  var legend = document.getElementById("view3d-legend");
  data.lines.forEach(function (l, k) {
    if (!l.legend) return;
    var label = document.createElement("label");
    var box = document.createElement("input");
    box.type = "checkbox"; box.checked = true;
    box.addEventListener("change", function () {
      data.lines.forEach(function (m, j) { if (m.group === l.group) shown[j] = box.checked; });
      draw();
    });
    var swatch = document.createElement("span");
    swatch.style.cssText = "display:inline-block;width:14px;height:4px;margin:0 4px 2px 8px;background:" + l.colour;
    label.appendChild(box); label.appendChild(swatch); label.appendChild(document.createTextNode(l.group));
    legend.appendChild(label);
  });
  canvas.dataset.lines = String(data.lines.length);
  draw();
})();
"""


def _decimate(points: np.ndarray, max_points: int) -> list[list[float]]:
    p = np.asarray(points, dtype=float)
    p = p[np.isfinite(p).all(axis=1)]
    if len(p) > max_points:
        p = p[np.linspace(0, len(p) - 1, max_points).round().astype(int)]
    return np.round(p, 4).tolist()


def view3d_lines(runs: Sequence[RunView], task: TaskView | None, max_points: int = 4000) -> list[dict]:
    """The polylines the view draws: each run's bead per layer, then the design on top of them."""
    lines: list[dict] = []
    design: list[dict] = []
    if task is not None:
        for k, (L, xy) in enumerate(sorted(task.layers.items())):
            z = np.full((len(xy), 1), task.layers_z.get(L, 0.0))
            design.append({"group": "design", "legend": k == 0, "colour": "#444444", "width": 1, "dash": True,
                          "layer": int(L) + 1, "p": _decimate(np.hstack([np.asarray(xy, float), z]), max_points)})
    for r in runs:
        for k, lv in enumerate(r.layers.values()):
            if len(lv.bead_xyz):
                lines.append({"group": f"printed: {r.label}", "legend": k == 0, "colour": r.colour, "width": 2,
                              "dash": False, "layer": lv.number, "p": _decimate(lv.bead_xyz, max_points)})
    return lines + design


def view3d_section(runs: Sequence[RunView], task: TaskView | None, max_points: int = 4000) -> str:
    """The report section: a canvas, its controls, the data and the script (empty when nothing to show)."""
    lines = view3d_lines(runs, task, max_points)
    if not lines:
        return ""
    data = json.dumps({"lines": lines}, separators=(",", ":")).replace("</", "<\\/")
    return ("<h2>The print in 3D</h2><p>The printed bead (each run's executed nozzle path) against the design "
            "(dark grey, dashed, drawn over it), heights stretched 4x. Drag to turn it, scroll or use the buttons to zoom, "
            "double-click to reset; the boxes show or hide a run.</p>"
            '<div class="view3d"><canvas id="view3d" width="900" height="560" '
            'style="border:1px solid #ccc;max-width:100%;cursor:grab"></canvas>'
            '<div><button id="view3d-in" type="button">zoom in</button> '
            '<button id="view3d-out" type="button">zoom out</button><span id="view3d-legend"></span></div></div>'
            f'<script type="application/json" id="view3d-data">{data}</script>'
            f"<script>{_SCRIPT}</script>")
