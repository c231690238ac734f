"""Pictures of a flowpipe (``check --plot F.png``): the enclosures a check computed, in the plane
and against time, with a few simulated runs over them, as Flow*, CORA and JuliaReach draw their
reach sets. A segment is drawn as the rectangle of its box (in the plane: its x and y ranges;
against time: its time interval by a variable's range)."""

from __future__ import annotations

import os
from collections.abc import Sequence
from typing import Any

import numpy as np
from matplotlib.axes import Axes
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.collections import PolyCollection
from matplotlib.figure import Figure

from ..sim.result import Run
from .plot import draw_picture, draw_property_regions, write_figure

REACH: dict[str, Any] = {"facecolor": "tab:blue", "edgecolor": "tab:blue", "alpha": 0.25, "linewidth": 0.3}


def _rectangles(segments, horizontal, vertical):
    """One rectangle per segment with finite ranges: (x range) by (y range), where each is a
    function of the segment."""
    out = []
    for s in segments:
        (a, b), (c, d) = horizontal(s), vertical(s)
        if all(np.isfinite([a, b, c, d])):
            out.append([(a, c), (b, c), (b, d), (a, d)])
    return out


def flowpipe_figure(segments: Sequence, runs: Sequence[Run], *, variables: Sequence[str], title: str) -> Figure:
    """The segments (each with ``t`` and ``box``) and the runs; the plane where x and y are variables."""
    plane = {"x", "y"} <= set(variables)
    first = [v for v in ("phi", "v", "theta") if v in variables]  # a robot's heading and speed first
    rest = first + [v for v in variables if v not in first]
    others = [v for v in rest if v not in ("x", "y")][:3] if plane else rest[:4]
    fig = Figure(figsize=(14, 7.5) if plane else (12, 2.6 * len(others) + 1.5), layout="constrained")
    FigureCanvasAgg(fig)
    if plane:
        grid = fig.add_gridspec(max(1, len(others)), 2, width_ratios=[1.25, 1])
        ax = fig.add_subplot(grid[:, 0])
        draw_picture(ax, runs)
        ax.add_collection(PolyCollection(_rectangles(segments, lambda s: s.box["x"], lambda s: s.box["y"]), **REACH))
        for run in runs:
            ax.plot(run.samples["x"], run.samples["y"], color="black", lw=0.8)
        ax.autoscale_view()
        draw_property_regions(ax, runs)
        ax.set_aspect("equal", adjustable="datalim")
        units = runs[0].samples.system.units if runs and runs[0].samples.system is not None else {}
        ax.set(
            xlabel=f"x [{units['x']}]" if "x" in units else "x",
            ylabel=f"y [{units['y']}]" if "y" in units else "y",
            title=f"reach set: {len(segments)} boxes; {len(runs)} simulated runs",
        )
        ax.grid(True, alpha=0.3)
        cells = [grid[k, 1] for k in range(len(others))]
    else:
        grid = fig.add_gridspec(len(others), 1)
        cells = [grid[k, 0] for k in range(len(others))]
    axes: list[Axes] = []
    for cell, name in zip(cells, others):
        ax = fig.add_subplot(cell, sharex=axes[0] if axes else None)
        ax.add_collection(PolyCollection(_rectangles(segments, lambda s: s.t, lambda s, n=name: s.box[n]), **REACH))
        for run in runs:
            ax.plot(run.samples.time, run.samples[name], color="black", lw=0.8)
        ax.autoscale_view()
        unit = runs[0].samples.system.units.get(name) if runs and runs[0].samples.system is not None else None
        ax.set_ylabel(f"{name} [{unit}]" if unit is not None else name)
        ax.grid(True, alpha=0.3)
        axes.append(ax)
    if axes:
        axes[-1].set_xlabel("time")
        for ax in axes[:-1]:
            ax.tick_params(labelbottom=False)
    fig.suptitle(title, fontsize=13)
    return fig


def plot_flowpipe(
    segments: Sequence, runs: Sequence[Run], path: str | os.PathLike, *, variables: Sequence[str], title: str
) -> None:
    """``flowpipe_figure`` written to ``path`` (.png, .pdf, .svg), whole or not at all."""
    write_figure(path, lambda: flowpipe_figure(segments, runs, variables=variables, title=title))
