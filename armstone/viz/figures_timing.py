"""Planning and solve-time figures: how long the controller's solves took, and the planner's times."""

from __future__ import annotations

import re
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from armstone.viz.mpl import CYCLE, figure
from armstone.viz.report_data import RunView, UpstreamView


def solve_time_figure(runs: Sequence[RunView], path: str | Path, *, dpi: int) -> Path | None:
    """Distribution of MPC solve wall times and iterations per run (all layers pooled).

    The dashed line is the period at which that run's solves were made (its real-time budget);
    solve times are wall times on the machine that ran the simulation. Counts are on a log scale,
    so the rare slow solves show.
    """
    have = [r for r in runs if any(lv.solve_time_s.size for lv in r.layers.values())]
    if not have:
        return None
    with figure(path, 7.0, 3.0, dpi, nrows=1, ncols=2) as (fig, (ax_t, ax_i)):
        all_ms = np.concatenate([1e3 * lv.solve_time_s for r in have for lv in r.layers.values()])
        all_ms = all_ms[np.isfinite(all_ms)]
        hi = float(np.percentile(all_ms, 99.5)) if all_ms.size else 1.0
        bins = np.linspace(0.0, max(hi, 1e-3) * 1.05, 60)
        max_it = max(int(lv.iterations.max()) for r in have for lv in r.layers.values() if lv.iterations.size)
        for run in have:
            ms = np.concatenate([1e3 * lv.solve_time_s for lv in run.layers.values()])
            ms = ms[np.isfinite(ms)]
            it = np.concatenate([lv.iterations for lv in run.layers.values()])
            ax_t.hist(np.clip(ms, 0, bins[-1]), bins=bins, histtype="step", color=run.colour, label=run.label)
            ax_i.hist(it, bins=np.arange(-0.5, max_it + 1.5), histtype="step", color=run.colour, label=run.label)
            rate = run.summary.get("solve_rate_hz")
            if rate is None:
                rates = [lv.metrics.get("solve_rate_hz") for lv in run.layers.values()]
                rates = [x for x in rates if x is not None and np.isfinite(x)]
                rate = float(np.mean(rates)) if rates else None
            if rate:
                ax_t.axvline(1e3 / rate, color=run.colour, ls="--", lw=0.8)
        ax_t.set_xlabel("solve wall time (ms); dashed: solve period")
        ax_t.set_ylabel("solves (log scale)")
        ax_t.set_yscale("log")
        ax_i.set_yscale("log")
        ax_t.set_title("MPC solve time")
        ax_t.legend(loc="upper right")
        ax_i.set_xlabel("iterations per solve")
        ax_i.set_title("Iterations")
    return Path(path)


_LAYER_TIME = re.compile(r"^layer(\d+)\.(.+_s)$")


def planning_figure(upstream: Sequence[UpstreamView], path: str | Path, *, dpi: int) -> Path | None:
    """Per-layer wall-clock times the planning stages report (timings named ``layer<L>.<name>_s``).

    One panel per stage, on a log axis: a 1,700 s print duration and a 1 s planning time both stay
    readable. Every series has its own colour (up to 20) and the legends sit beside the panels.
    """
    from matplotlib import colormaps

    series: dict[str, dict[str, dict[int, float]]] = {}
    for up in upstream:
        for name, value in sorted(up.timings.items()):
            m = _LAYER_TIME.match(name)
            if m and value is not None and np.isfinite(value) and value > 0:
                series.setdefault(up.stage, {}).setdefault(m.group(2), {})[int(m.group(1))] = float(value)
    if not series:
        return None
    stages = sorted(series)
    layers = sorted({L for per in series.values() for s in per.values() for L in s})
    palette = [colormaps["tab20"](i) for i in (0, 2, 4, 6, 8, 10, 12, 14, 16, 18, 1, 3, 5, 7, 9, 11, 13, 15, 17, 19)]
    k = 0
    with figure(path, 8.0, 1.2 + 1.9 * len(stages), dpi, nrows=len(stages), ncols=1, sharex=True) as (fig, axes):
        axes = np.atleast_1d(axes)
        for ax, stage in zip(axes, stages):
            names = sorted(series[stage])
            width = 0.8 / len(names)
            for j, name in enumerate(names):
                xs = [L + 1 + (j - (len(names) - 1) / 2) * width for L in layers if L in series[stage][name]]
                ys = [series[stage][name][L] for L in layers if L in series[stage][name]]
                ax.bar(xs, ys, width=width, color=palette[k % len(palette)], label=name)
                k += 1
            ax.set_yscale("log")
            values = [v for s_ in series[stage].values() for v in s_.values()]
            # whole decades, so bar heights compare by eye (a log axis would otherwise zoom on 1700-1731 s)
            ax.set_ylim(10.0 ** np.floor(np.log10(min(values))), 10.0 ** (np.ceil(np.log10(max(values) * 1.01))))
            ax.set_ylabel("wall time (s, log)")
            ax.set_title(f"{stage}", loc="left")
            ax.legend(loc="center left", bbox_to_anchor=(1.01, 0.5), fontsize=7, frameon=False)
        axes[-1].set_xticks([L + 1 for L in layers])
        axes[-1].set_xlabel("layer")
        fig.suptitle("Planning times per layer, as the planning stages report them")
    return Path(path)
