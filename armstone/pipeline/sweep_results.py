"""A sweep's results: every point's metrics (CSV), per axis value mean and spread over seeds
(CSV), and a PNG of the metrics that vary."""

from __future__ import annotations

import csv
import math
from collections import defaultdict
from typing import Any

from armstone.pipeline.metrics import flatten

_PLOTTED = 4


def _is_seed(axis: str) -> bool:
    return axis.split(".")[-1] == "seed"


def _rows(folder: Any) -> list[dict[str, Any]]:
    return folder.read_points()


def write_results(folder: Any, sweep: Any, plot_metrics: list[str] | None = None) -> None:
    points = _rows(folder)
    metric_names = sorted({m for p in points for m in flatten(p["metrics"])})
    with (folder.dir / "results.csv").open("w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["point", "state", *sweep.axes, *metric_names])
        for p in points:
            flat = flatten(p["metrics"])
            w.writerow([p["index"], p["state"], *(p["values"].get(a) for a in sweep.axes),
                        *(flat.get(m, "") for m in metric_names)])
    group_axes = [a for a in sweep.axes if not _is_seed(a)]
    groups: dict[tuple[Any, ...], list[dict[str, float]]] = defaultdict(list)
    for p in points:
        if p["state"] == "done":
            groups[tuple(str(p["values"].get(a)) for a in group_axes)].append(flatten(p["metrics"]))
    summary: dict[tuple[Any, ...], dict[str, tuple[float, float, int]]] = {}
    with (folder.dir / "summary.csv").open("w", newline="") as f:
        w = csv.writer(f)
        w.writerow([*group_axes, "metric", "mean", "std", "n"])
        for g, runs in sorted(groups.items()):
            summary[g] = {}
            for m in metric_names:
                vals = [r[m] for r in runs if m in r and math.isfinite(r[m])]
                if not vals:
                    continue
                mean = sum(vals) / len(vals)
                std = math.sqrt(sum((v - mean) ** 2 for v in vals) / len(vals))
                summary[g][m] = (mean, std, len(vals))
                w.writerow([*g, m, f"{mean:.9g}", f"{std:.9g}", len(vals)])
    plot = getattr(sweep, "plot", None)
    if plot is not None:
        _plot_lines(folder, plot, points, plot_metrics or plot.metrics or _varying(summary, metric_names))
    else:
        _plot(folder, group_axes, summary, metric_names, plot_metrics)


def _number(v: Any) -> float:
    try:
        return float(v)
    except (TypeError, ValueError):
        return math.nan


def _plot_lines(folder: Any, plot: Any, points: list[dict[str, Any]], metrics: list[str]) -> None:
    """Each metric against ``plot.x`` (an axis or a metric), a line per ``plot.series`` value; mean over
    the points that share both (seeds), their spread as error bars."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    done = [(p["values"], flatten(p["metrics"])) for p in points if p["state"] == "done"]
    lines: dict[str, dict[float, list[dict[str, float]]]] = defaultdict(lambda: defaultdict(list))
    for values, flat in done:
        x = _number(values[plot.x]) if plot.x in values else flat.get(plot.x, math.nan)
        if math.isfinite(x):
            lines[str(values.get(plot.series, "")) if plot.series else ""][x].append(flat)
    fig, axes = plt.subplots(1, max(len(metrics), 1), figsize=(4.2 * max(len(metrics), 1), 3.6), squeeze=False)
    for ax, m in zip(axes[0], metrics):
        for label, by_x in sorted(lines.items()):
            xs = sorted(by_x)
            vals = [[r[m] for r in by_x[x] if m in r and math.isfinite(r[m])] for x in xs]
            keep = [i for i, v in enumerate(vals) if v]
            mean = [sum(vals[i]) / len(vals[i]) for i in keep]
            std = [math.sqrt(sum((v - mu) ** 2 for v in vals[i]) / len(vals[i])) for i, mu in zip(keep, mean)]
            ax.errorbar([xs[i] for i in keep], mean, yerr=std, marker="o", capsize=3,
                        label=f"{plot.series.split('.')[-1]} = {label}" if plot.series else None)
        ax.set_xlabel(plot.x, fontsize=8)
        ax.set_title(m, fontsize=9)
        ax.grid(alpha=0.3)
        if plot.series:
            ax.legend(fontsize=7)
    if not metrics:
        axes[0][0].text(0.5, 0.5, "no metric varies across points", ha="center", va="center")
        axes[0][0].set_axis_off()
    fig.tight_layout()
    fig.savefig(folder.dir / "plot.png", dpi=110, metadata={"Software": None})
    plt.close(fig)


def _varying(summary: dict[tuple[Any, ...], dict[str, tuple[float, float, int]]], names: list[str]) -> list[str]:
    spread = []
    for m in names:
        means = [s[m][0] for s in summary.values() if m in s]
        stds = [s[m][1] for s in summary.values() if m in s]
        if len(means) < 1:
            continue
        scale = max(abs(v) for v in means) or 1.0
        rng = (max(means) - min(means) + max(stds)) / scale
        if rng > 1e-9:
            spread.append((rng, m))
    return [m for _, m in sorted(spread, reverse=True)[:_PLOTTED]]


def _plot(folder: Any, group_axes: list[str], summary: dict[tuple[Any, ...], dict[str, tuple[float, float, int]]],
          names: list[str], chosen: list[str] | None) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    metrics = chosen or _varying(summary, names)
    groups = sorted(summary)
    fig, axes = plt.subplots(1, max(len(metrics), 1), figsize=(4 * max(len(metrics), 1), 3.5), squeeze=False)
    labels = [", ".join(g) or "all" for g in groups]
    for ax, m in zip(axes[0], metrics):
        means = [summary[g].get(m, (math.nan, 0, 0))[0] for g in groups]
        stds = [summary[g].get(m, (0, 0, 0))[1] for g in groups]
        ax.bar(range(len(groups)), means, yerr=stds, capsize=3, color="#4c72b0")
        ax.set_xticks(range(len(groups)), labels, rotation=30, ha="right", fontsize=8)
        ax.set_title(m, fontsize=9)
    if not metrics:
        axes[0][0].text(0.5, 0.5, "no metric varies across points", ha="center", va="center")
        axes[0][0].set_axis_off()
    fig.suptitle(f"mean and spread over seeds by {', '.join(group_axes) or 'point'}", fontsize=10)
    fig.tight_layout()
    fig.savefig(folder.dir / "plot.png", dpi=110, metadata={"Software": None})
    plt.close(fig)
