"""The envelope figures of a sweep, as PNG bytes.

Numeric axes are plotted; an axis with non-numeric values (e.g. the
controller type) splits the figure into one panel or line per value, so a
sweep over ``controller`` gives the comparison.  One numeric axis: the
metric against it, failed and diverged runs marked.  Two: a heat map of the
metric, diverged and failed cells drawn distinct.  Sampled (Monte Carlo or
Latin hypercube): a histogram of the metric and the fraction that tracks.
"""

import math
import textwrap
from typing import Any

import numpy as np
from matplotlib.colors import ListedColormap
from matplotlib.figure import Figure

from fmu_ctrl.outputs.pyplot_files import plt, png_bytes
from fmu_ctrl.sweep.file import Sweep
from fmu_ctrl.sweep.output import cell, tracks

#: Characters per line of a figure title (a 7-inch figure at 9 pt).
TITLE_WIDTH = 90

STATUS_MARKERS = {"diverged": ("x", "tab:red"), "failed": ("s", "black")}

#: Magnitudes the figures plot: matplotlib's scales and margins overflow near the
#: ends of the double range (1e308, 5e-324), so a value beyond is not plotted as a
#: number (a label is then a panel of its own, a metric a missing point).
PLOT_RANGE = (1e-300, 1e300)


def is_number(value: Any) -> bool:
    """Return whether a label is a number the figures can place on a scale (not a bool).

    NaN, infinity (a journal may hold them) and magnitudes beyond :data:`PLOT_RANGE`
    are not: the axis is then drawn as one panel per value.
    """
    return isinstance(value, int | float) and not isinstance(value, bool) and finite(value)


def finite(value: Any) -> bool:
    """Return whether a value is a number the figures can plot (0, or within PLOT_RANGE)."""
    if not isinstance(value, int | float) or not math.isfinite(value):
        return False
    return value == 0 or PLOT_RANGE[0] <= abs(value) <= PLOT_RANGE[1]


def split_axes(records: list[dict[str, Any]], sweep: Sweep) -> tuple[list[str], list[str]]:
    """Return the numeric grid axes (plotted) and the other grid axes (one panel each)."""
    numeric, facets = [], []
    for axis in sweep.axes:
        if axis.sampled:
            continue
        values = [r["labels"].get(axis.name) for r in records]
        (numeric if all(is_number(v) for v in values) else facets).append(axis.name)
    return numeric, facets


def facet_groups(records: list[dict[str, Any]], facets: list[str]) -> dict[str, list[dict]]:
    """Return the records grouped by their facet labels (one group when there are none)."""
    groups: dict[str, list[dict]] = {}
    for record in records:
        key = ", ".join(f"{f}={cell(record['labels'].get(f))}" for f in facets) or "all runs"
        groups.setdefault(key, []).append(record)
    return dict(sorted(groups.items()))


def sweep_figures(records: dict[str, dict[str, Any]], sweep: Sweep) -> dict[str, bytes]:
    """Return the figures for a sweep's finished runs, by file name."""
    rows = [records[k] for k in sorted(records)]
    if not rows:
        return {}
    numeric, facets = split_axes(rows, sweep)
    groups = facet_groups(rows, facets)
    if sweep.sampling:
        return {"envelope_histogram.png": png_bytes(histogram_figure(groups, sweep))}
    if len(numeric) == 1:
        return {"envelope_line.png": png_bytes(line_figure(groups, numeric[0], sweep))}
    if len(numeric) == 2:
        return {"envelope_heatmap.png": png_bytes(heatmap_figure(groups, numeric, sweep))}
    return {"envelope_fraction.png": png_bytes(fraction_figure(groups, sweep))}


def line_figure(groups: dict[str, list[dict]], axis: str, sweep: Sweep) -> Figure:
    """Return the metric against one axis, a line per panel value, failures marked on top."""
    fig, ax = plt.subplots(figsize=(7, 4.2))
    ok_values = [r[sweep.metric] for g in groups.values() for r in g if finite(r.get(sweep.metric))]
    ok_values = [abs(v) for v in ok_values if v != 0] or [1.0]
    top = max(ok_values) * 3.0
    for name, group in groups.items():
        group = sorted(group, key=lambda r: r["labels"][axis])
        x = [r["labels"][axis] for r in group]
        y = [abs(r[sweep.metric]) if finite(r.get(sweep.metric)) else np.nan for r in group]
        (line,) = ax.plot(x, y, "o-", label=name)
        for status, (marker, color) in STATUS_MARKERS.items():
            bad = [r["labels"][axis] for r in group if r["status"] == status]
            if bad:
                ax.scatter(bad, [top] * len(bad), marker=marker, color=color, zorder=3,
                           label=f"{status} ({name})")  # fmt: skip
    ax.axhline(sweep.tracking_tolerance, color="gray", ls="--", lw=1, label="tracking tolerance")
    ax.set_yscale("log")
    ax.set_xlabel(axis)
    ax.set_ylabel(f"{sweep.metric} (max over joints)")
    ax.set_title(sweep_title(groups, sweep), fontsize=9)
    ax.legend(fontsize=7)
    ax.grid(True, which="both", alpha=0.3)
    fig.tight_layout()
    return fig


def heatmap_figure(groups: dict[str, list[dict]], axes: list[str], sweep: Sweep) -> Figure:
    """Return a heat map of log10(metric) per panel: diverged red, failed black, tracking dotted."""
    fig, panels = plt.subplots(1, len(groups), figsize=(5.2 * len(groups), 4.4), squeeze=False)
    xs = sorted({r["labels"][axes[1]] for g in groups.values() for r in g})
    ys = sorted({r["labels"][axes[0]] for g in groups.values() for r in g})
    image = None
    logs = [math.log10(max(abs(r[sweep.metric]), 1e-12)) for g in groups.values() for r in g
            if r["status"] == "ok" and finite(r.get(sweep.metric))] or [0.0]  # fmt: skip
    low, high = min(logs), max(max(logs), min(logs) + 1e-3)  # one colour scale for every panel
    for ax, (name, group) in zip(panels[0], groups.items(), strict=True):
        value = np.full((len(ys), len(xs)), np.nan)
        state = np.zeros((len(ys), len(xs)))  # 0 none, 1 diverged, 2 failed
        for r in group:
            i, j = ys.index(r["labels"][axes[0]]), xs.index(r["labels"][axes[1]])
            if r["status"] == "ok" and finite(r.get(sweep.metric)):
                value[i, j] = math.log10(max(abs(r[sweep.metric]), 1e-12))
            state[i, j] = {"diverged": 1, "failed": 2}.get(r["status"], 0)
            if tracks(r):
                ax.plot(j, i, "w.", ms=4)
        image = ax.imshow(value, origin="lower", cmap="viridis", aspect="auto", vmin=low, vmax=high)
        bad = np.ma.masked_equal(state, 0)
        ax.imshow(bad, origin="lower", cmap=ListedColormap(["tab:red", "black"]), vmin=1, vmax=2,
                  aspect="auto")  # fmt: skip
        ax.set_xticks(range(len(xs)), [f"{v:g}" for v in xs], rotation=45, fontsize=7)
        ax.set_yticks(range(len(ys)), [f"{v:g}" for v in ys], fontsize=7)
        ax.set_xlabel(axes[1])
        ax.set_ylabel(axes[0])
        tracked = sum(tracks(r) for r in group)
        ax.set_title(f"{name}\ntracks {tracked}/{len(group)} (white dot); red diverged, "
                     "black failed", fontsize=8)  # fmt: skip
    if image is not None:
        fig.colorbar(image, ax=panels[0].tolist(), label=f"log10 {sweep.metric}")
    fig.suptitle(sweep.name, fontsize=10)
    return fig


def histogram_figure(groups: dict[str, list[dict]], sweep: Sweep) -> Figure:
    """Return histograms of the metric over the sampled runs, one per panel value."""
    fig, ax = plt.subplots(figsize=(7, 4.2))
    values = [abs(r[sweep.metric]) for g in groups.values() for r in g
              if r["status"] == "ok" and finite(r.get(sweep.metric))]  # fmt: skip
    positive = [v for v in values if v > 0] or [1e-3]
    bins = np.geomspace(min(positive), max(positive) * 1.0001, 30)
    for name, group in groups.items():
        mine = [abs(r[sweep.metric]) for r in group
                if r["status"] == "ok" and finite(r.get(sweep.metric))]  # fmt: skip
        tracked = sum(tracks(r) for r in group)
        bad = len(group) - len(mine)
        # Outlines, not filled bars: two controllers with the same runs would hide each other.
        ax.hist(mine, bins=bins, histtype="step", linewidth=1.5,
                label=f"{name}: tracks {tracked}/{len(group)}, {bad} diverged/failed")  # fmt: skip
    ax.axvline(sweep.tracking_tolerance, color="gray", ls="--", lw=1, label="tracking tolerance")
    ax.set_xscale("log")
    ax.set_xlabel(f"{sweep.metric} (max over joints), runs that reached the stop time")
    ax.set_ylabel("runs")
    ax.set_title(sweep_title(groups, sweep), fontsize=9)
    ax.legend(fontsize=7)
    fig.tight_layout()
    return fig


def fraction_figure(groups: dict[str, list[dict]], sweep: Sweep) -> Figure:
    """Return the metric per panel value (worst run), coloured by whether every run tracks."""
    fig, ax = plt.subplots(figsize=(7, 4.2))
    names = list(groups)
    worst, colours = [], []
    for group in groups.values():
        values = [abs(r[sweep.metric]) for r in group if finite(r.get(sweep.metric))]
        worst.append(max(values) if values else np.nan)
        every = all(tracks(r) for r in group)
        colours.append("tab:green" if every else "tab:red")
    ax.bar(range(len(names)), worst, color=colours)
    ax.axhline(sweep.tracking_tolerance, color="gray", ls="--", lw=1, label="tracking tolerance")
    ax.set_xticks(range(len(names)), names, rotation=20, fontsize=7)
    ax.set_yscale("log")
    ax.set_ylabel(f"{sweep.metric} (max over joints and runs)")
    ax.set_title(sweep_title(groups, sweep, " (green: all track)"), fontsize=9)
    ax.legend(fontsize=7)
    fig.tight_layout()
    return fig


def sweep_title(groups: dict[str, list[dict]], sweep: Sweep, suffix: str = "") -> str:
    """Return a figure title: the sweep's name and what tracks, wrapped to the figure's width."""
    return textwrap.fill(f"{sweep.name}: {fraction_text(groups, sweep)}{suffix}", TITLE_WIDTH)


def fraction_text(groups: dict[str, list[dict]], sweep: Sweep) -> str:
    """Return 'tracks k/n' per panel value, for a title."""
    parts = [f"{name}: {sum(tracks(r) for r in g)}/{len(g)}" for name, g in groups.items()]
    return "tracks " + "; ".join(parts)
