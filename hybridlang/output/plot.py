"""Figures of simulation runs: the trajectory in the plane, or each variable, and the modes over time.

Colour always means the mode of one automaton (``Controller`` if there is one); line style and
marker shape tell the runs apart. Rendering uses the Agg canvas only (no screen, no pyplot state).
"""

from __future__ import annotations

import io
import math
import os
import warnings
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from matplotlib import colormaps
from matplotlib.axes import Axes
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.patches import Patch, Rectangle
from matplotlib.transforms import blended_transform_factory

from hybridlang.atomic import OutputError, atomic_write
from hybridlang.sim.result import Run

FORMATS = {".png": "png", ".pdf": "pdf", ".svg": "svg"}
MAX_PANELS = 8  # variable panels in the time layout; the rest share the last one
RUN_STYLES = ("-", "--", ":", "-.")
RUN_MARKERS = ("o", "s", "^", "D", "v", "P", "h", "<", ">")
FAIL: dict[str, Any] = {"marker": "X", "color": "red", "markersize": 11, "markeredgecolor": "darkred", "zorder": 6}


@dataclass
class _Context:
    modes: dict[str, list[str]]  # automaton -> mode names (declared order, then any others seen)
    colours: dict[str, dict[str, tuple]]  # automaton -> mode -> colour
    chosen: str | None  # the automaton whose mode colours trajectories and bands
    stepped: list[str]  # automata with more than one mode: one step plot each
    mark: tuple[float, str] | None = None  # an instant of the first run to mark (a counterexample's failure), its label
    variables: Sequence[str] | None = None  # what the time layout draws (variables and lets); None: every variable


def plot_runs(
    runs: Sequence[Run],
    path: str | os.PathLike,
    *,
    automata: Mapping[str, Sequence[str]],
    title: str | None = None,
    mark: tuple[float, str] | None = None,
    variables: Sequence[str] | None = None,
) -> None:
    """Draw ``runs`` into one figure and write it to ``path`` (format from the extension).

    Raises OutputError for an unsupported extension or an unwritable target (nothing is written),
    ValueError when ``runs`` is empty.
    """
    write_figure(path, lambda: figure_of(runs, automata=automata, title=title, mark=mark, variables=variables))


def write_figure(path: str | os.PathLike, draw: Callable[[], Figure]) -> None:
    """The figure ``draw()`` makes, written to ``path`` in the format its extension names (the
    extension checked before anything is drawn), whole or not at all."""
    suffix = Path(path).suffix.lower()
    if suffix not in FORMATS:
        raise OutputError(
            f"cannot write {path}: unsupported figure format {suffix or '(none)'!r}; use one of {', '.join(FORMATS)}"
        )
    buffer = io.BytesIO()
    draw().savefig(buffer, format=FORMATS[suffix], dpi=110)
    atomic_write(path, lambda handle: handle.write(buffer.getvalue()))


def figure_of(
    runs: Sequence[Run],
    *,
    automata: Mapping[str, Sequence[str]],
    title: str | None = None,
    mark: tuple[float, str] | None = None,
    variables: Sequence[str] | None = None,
) -> Figure:
    """``runs`` drawn into one matplotlib Figure (what ``plot_runs`` writes): the path in the
    plane where the runs have x and y, else each variable against time; ``variables``: draw these
    (variables or lets) against time instead. ``mark``: an instant of the first run, marked in
    every panel with its label (a counterexample's failing instant). ValueError when ``runs`` is
    empty, KeyError (listing the names) for a name the runs do not have."""
    if not runs:
        raise ValueError("no runs to plot")
    ctx = _context(runs, automata)
    ctx.mark, ctx.variables = mark, variables
    if variables is not None:
        for name in variables:
            runs[0].samples[name]  # a KeyError that lists the names
    plane = variables is None and all({"x", "y"} <= set(r.samples.variables) for r in runs)
    fig = Figure(
        figsize=(14, 7.5) if plane else (12, min(3.0 + 1.9 * (len(_groups(runs, variables)) + len(ctx.stepped)), 16)),
        layout="constrained",
    )
    FigureCanvasAgg(fig)
    (_plane_figure if plane else _time_figure)(fig, runs, ctx)
    fig.suptitle(title or _default_title(runs, ctx, plane), fontsize=14)
    return fig


def draw_runs(runs: Sequence[Run], path: str | os.PathLike | None = None, title: str | None = None) -> Figure:
    """``Run.plot``: the runs' Figure (the automata's modes from the runs' system), written to
    ``path`` as well when given."""
    system = runs[0].samples.system if runs else None
    automata = {a.name: a.mode_names for a in system.automata} if system is not None else {}
    if path is not None:
        plot_runs(runs, path, automata=automata, title=title)
    return figure_of(runs, automata=automata, title=title)


def _context(runs: Sequence[Run], automata: Mapping[str, Sequence[str]]) -> _Context:
    modes = {name: list(declared) for name, declared in automata.items()}
    for run in runs:
        for name in run.samples.automata:
            known = modes.setdefault(name, [])
            known.extend(m for m in dict.fromkeys(run.samples.mode_of(name)) if m not in known)
    # one colour per mode name, the same in every panel and every automaton (a name shared by two
    # automata keeps one colour; two names never share one), in the order the spec declares them
    distinct = list(dict.fromkeys(m for names in modes.values() for m in names))
    palette = mode_palette(len(distinct))
    of_name = {m: palette[i % len(palette)] for i, m in enumerate(distinct)}
    colours = {name: {m: of_name[m] for m in names} for name, names in modes.items()}
    system = runs[0].samples.system if runs else None
    for (automaton, mode), colour in (system.colours if system is not None else {}).items():
        if automaton in colours:  # the spec's own colours (picture { colour A.M: "..." })
            colours[automaton][mode] = colour
    stepped = [name for name, names in modes.items() if len(names) > 1]
    chosen = "Controller" if "Controller" in modes else (stepped[0] if stepped else next(iter(modes), None))
    return _Context(modes, colours, chosen, stepped)


def mode_palette(count: int) -> list[tuple[float, float, float]]:
    """Distinct colours for ``count`` mode names: tab10 up to 10; then tab20's ten strong colours
    followed by its ten light ones (so the first ten names keep ten different hues), then those
    of tab20b and tab20c (60 in all); beyond that they repeat."""
    if count <= 10:
        return list(_palette("tab10"))
    out = []
    for name in ("tab20", "tab20b", "tab20c") if count > 20 else ("tab20",):
        colours = list(_palette(name))
        out += colours[0::2] + colours[1::2]
    return out


def _palette(name: str) -> Sequence[tuple[float, float, float]]:
    """The colours of a qualitative colormap (``tab10``, ``tab20``)."""
    # matplotlib's stubs say Colormap, which has no colours; these two are ListedColormaps of RGB
    return colormaps[name].colors  # type: ignore[attr-defined]


def _label(run: Run) -> str:
    return run.scenario or "nominal"


def _legend_label(run: Run) -> str:
    if run.ok:
        return _label(run)
    message = run.message if len(run.message) <= 70 else run.message[:67] + "..."
    return f"{_label(run)}: FAILED ({run.status.value}) at t={run.time:g}" + (f": {message}" if message else "")


def _default_title(runs: Sequence[Run], ctx: _Context, plane: bool) -> str:
    what = "Trajectory and modes" if plane else "Variables and modes"
    who = f" of {ctx.chosen}" if ctx.chosen else ""
    return f"{what}{who}: {len(runs)} run{'s' * (len(runs) != 1)}"


def _stretches(time: np.ndarray, modes: Sequence[str]) -> list[tuple[str, int, int]]:
    """Maximal pieces in one mode as (mode, first, last) sample indices, both included.

    The segment between samples k-1 and k has the mode of sample k; the zero-length segment
    between the two samples of a jump belongs to no piece.
    """
    out: list[tuple[str, int, int]] = []
    for k in range(1, len(time)):
        if time[k] == time[k - 1]:
            continue
        if out and out[-1][0] == modes[k] and out[-1][2] == k - 1:
            out[-1] = (modes[k], out[-1][1], k)
        else:
            out.append((modes[k], k - 1, k))
    return out


def _draw_coloured(ax: Axes, run: Run, xs: np.ndarray, ys: np.ndarray, ctx: _Context, style: str) -> None:
    """Plot ys against xs piecewise, coloured by the chosen automaton's mode; resets dotted grey."""
    time = run.samples.time
    modes = run.samples.mode_of(ctx.chosen) if ctx.chosen in run.samples.automata else [""] * len(time)
    colours = ctx.colours.get(ctx.chosen, {}) if ctx.chosen is not None else {}
    for mode, a, b in _stretches(time, modes):
        ax.plot(xs[a : b + 1], ys[a : b + 1], color=colours.get(mode, "black"), ls=style, lw=2)
    for k in np.flatnonzero(np.diff(time) == 0):
        if xs[k] != xs[k + 1] or ys[k] != ys[k + 1]:
            ax.plot(xs[k : k + 2], ys[k : k + 2], color="0.5", ls=":", lw=1)


def _mark_jumps(ax: Axes, runs: Sequence[Run]) -> None:
    for t in sorted({ev.time for run in runs for ev in run.events}):
        ax.axvline(t, color="0.55", lw=0.6, alpha=0.6, zorder=0)


def _mark_failure(ax: Axes, run: Run, xs: np.ndarray, ys: np.ndarray) -> int | None:
    """A red cross at the last finite point of a failed run; returns its index."""
    finite = np.flatnonzero(np.isfinite(xs) & np.isfinite(ys))
    if run.ok or not len(finite):
        return None
    ax.plot(xs[finite[-1]], ys[finite[-1]], ls="none", **FAIL)
    return int(finite[-1])


def _run_handles(runs: Sequence[Run], marker: bool, failures: bool = True) -> list[Line2D]:
    handles = [
        Line2D(
            [],
            [],
            color="0.25",
            ls=RUN_STYLES[i % len(RUN_STYLES)],
            lw=1.6,
            marker=RUN_MARKERS[i % len(RUN_MARKERS)] if marker else None,
            mfc="white",
            label=_label(run),
        )
        for i, run in enumerate(runs)
    ]
    handles += [Line2D([], [], ls="none", label=_legend_label(run), **FAIL) for run in runs if failures and not run.ok]
    return handles


def _mode_handles(ctx: _Context, alpha: float = 1.0) -> list[Patch]:
    if ctx.chosen is None:
        return []
    return [Patch(color=c, alpha=alpha, label=m) for m, c in ctx.colours[ctx.chosen].items()]


def draw_picture(ax: Axes, runs: Sequence[Run]) -> None:
    """The spec's reference geometry (``picture { path ...; box ...; point ... }``) in the plane,
    under the runs, each labelled with its name."""
    system = runs[0].samples.system if runs else None
    for item in system.picture if system is not None else ():
        if item.kind == "path":
            xs, ys = zip(*item.points)
            ax.plot(xs, ys, color="0.45", ls="--", lw=1.2, marker="o", ms=4, zorder=1)
            ax.annotate(item.name, item.points[0], xytext=(5, -12), textcoords="offset points", color="0.35", fontsize=9)
        elif item.kind == "box":
            (x0, y0), (x1, y1) = item.points
            ax.add_patch(Rectangle((x0, y0), x1 - x0, y1 - y0, facecolor="0.8", edgecolor="0.4", hatch="//", zorder=1))
            ax.annotate(
                item.name, (0.5 * (x0 + x1), 0.5 * (y0 + y1)), ha="center", va="center", color="0.2", fontsize=9, zorder=2
            )
        else:
            ax.plot(*item.points[0], marker="P", ms=11, color="0.25", zorder=2)
            ax.annotate(item.name, item.points[0], xytext=(6, 6), textcoords="offset points", color="0.25", fontsize=9)


def draw_property_regions(ax: Axes, runs: Sequence[Run]) -> None:
    """The regions of the spec's properties that are boxes or half-planes in x and y
    (output/regions.py): what an always property forbids in red, what a reachable or eventually
    property aims at in green, each labelled with the property; drawn last, within the limits
    the runs set (a half-plane is shaded up to them)."""
    from .regions import property_regions

    system = runs[0].samples.system if runs else None
    if system is None:
        return
    regions = property_regions(system)
    if not regions:
        return
    (xa, xb), (ya, yb) = ax.get_xlim(), ax.get_ylim()
    for r in regions:
        # a direction without any bound spans the axes whatever their final limits (axes fraction
        # 0 to 1); otherwise data coordinates, an open end at the limit the runs set
        full_x = r.x == (-math.inf, math.inf)
        full_y = r.y == (-math.inf, math.inf)
        x0, x1 = (0.0, 1.0) if full_x else (max(r.x[0], xa), min(r.x[1], xb))
        y0, y1 = (0.0, 1.0) if full_y else (max(r.y[0], ya), min(r.y[1], yb))
        if x0 >= x1 or y0 >= y1:
            continue
        transform = blended_transform_factory(ax.transAxes if full_x else ax.transData, ax.transAxes if full_y else ax.transData)
        colour = "red" if r.forbidden else "green"
        hatch = "xx" if r.forbidden else ".."
        ax.add_patch(
            Rectangle(
                (x0, y0),
                x1 - x0,
                y1 - y0,
                transform=transform,
                facecolor="none",
                edgecolor=colour,
                hatch=hatch,
                lw=1.2,
                alpha=0.6,
                zorder=3,
            )
        )
        ax.annotate(
            r.property,
            (x0, y1),
            xycoords=transform,
            xytext=(2, -10),
            textcoords="offset points",
            color=colour,
            fontsize=8,
            zorder=3,
        )


def _draw_plane(ax: Axes, runs: Sequence[Run], ctx: _Context) -> None:
    draw_picture(ax, runs)
    for i, run in enumerate(runs):
        x, y = run.samples["x"], run.samples["y"]
        if not len(x):
            continue
        _draw_coloured(ax, run, x, y, ctx, RUN_STYLES[i % len(RUN_STYLES)])
        marker = RUN_MARKERS[i % len(RUN_MARKERS)]
        ax.plot(x[:1], y[:1], marker=marker, ms=9, mfc="white", mec="black", mew=1.5, ls="none", zorder=5)
        ax.annotate(_label(run), (x[0], y[0]), xytext=(7, 7), textcoords="offset points", fontsize=9)
        if run.ok:
            ax.plot(x[-1:], y[-1:], marker=marker, ms=9, mfc="black", mec="black", ls="none", zorder=5)
        elif (k := _mark_failure(ax, run, x, y)) is not None:
            ax.annotate(run.status.value, (x[k], y[k]), xytext=(8, -12), textcoords="offset points", color="red", fontsize=9)
    if ctx.mark is not None and runs and len(runs[0].samples.time):
        t_mark, text = ctx.mark
        first = runs[0].samples
        xm, ym = np.interp(t_mark, first.time, first["x"]), np.interp(t_mark, first.time, first["y"])
        ax.plot([xm], [ym], marker="*", ms=16, color="red", mec="darkred", ls="none", zorder=7)
        ax.annotate(text, (xm, ym), xytext=(9, -14), textcoords="offset points", color="red", fontsize=9)
    ax.set_aspect("equal", adjustable="datalim")
    ax.set(xlabel=label(runs, "x"), ylabel=label(runs, "y"))
    ax.grid(True, alpha=0.3)
    draw_property_regions(ax, runs)
    colour = f"; colour = {ctx.chosen} mode" if ctx.chosen else ""
    modes = ax.legend(
        handles=_mode_handles(ctx),
        title=f"Path in the plane{colour}",
        loc="lower center",
        bbox_to_anchor=(0.5, 1.0),
        ncol=max(1, min(len(_mode_handles(ctx)), 6)),
        frameon=False,
        fontsize=10,
        title_fontsize=12,
    )
    ax.add_artist(modes).set_clip_on(False)  # else the layout ignores it
    generic = [
        Line2D([], [], marker="o", mfc="white", mec="black", ls="none", label="start"),
        Line2D([], [], marker="o", mfc="black", mec="black", ls="none", label="end"),
    ]
    ax.legend(
        handles=_run_handles(runs, True) + generic,
        title="runs",
        loc="upper center",
        bbox_to_anchor=(0.5, -0.09),
        borderaxespad=0,
        fontsize=9,
        ncol=2,
    )


def _draw_modes(ax: Axes, runs: Sequence[Run], ctx: _Context, automaton: str) -> None:
    """Step plot of one automaton's mode; runs are offset slightly so coinciding steps stay visible."""
    names = ctx.modes[automaton]
    for i, run in enumerate(runs):
        if automaton not in run.samples.automata or not len(run.samples.time):
            continue
        offset = (i - (len(runs) - 1) / 2) * min(0.12, 0.5 / len(runs))
        level = np.array([names.index(m) for m in run.samples.mode_of(automaton)], float) + offset
        ax.plot(run.samples.time, level, color="0.3", lw=0.8, ls=RUN_STYLES[i % len(RUN_STYLES)])
        for mode, a, b in _stretches(run.samples.time, run.samples.mode_of(automaton)):
            ax.plot(
                run.samples.time[a : b + 1], level[a : b + 1], color=ctx.colours[automaton][mode], lw=3, solid_capstyle="butt"
            )
        _mark_failure(ax, run, run.samples.time, level)
    ax.set_yticks(range(len(names)), names)
    for tick, mode in zip(ax.get_yticklabels(), names):
        tick.set_color(ctx.colours[automaton][mode])
    ax.set_ylim(-0.6, len(names) - 0.4)
    ax.set_ylabel(f"{automaton}\nmode")
    ax.grid(True, axis="y", alpha=0.3)


def unit_of(runs: Sequence[Run], name: str) -> str | None:
    """The unit the spec declares for ``name`` (its text), if any."""
    system = runs[0].samples.system if runs else None
    unit = system.units.get(name) if system is not None else None
    return str(unit) if unit is not None else None


def label(runs: Sequence[Run], name: str) -> str:
    """An axis label: the name and, where the spec declares one, its unit (``x [m]``)."""
    unit = unit_of(runs, name)
    return f"{name} [{unit}]" if unit is not None else name


def shown_in_degrees(runs: Sequence[Run], name: str) -> bool:
    """A heading ``phi`` in radians (declared so, or with no unit) is drawn in degrees."""
    return name == "phi" and unit_of(runs, name) in (None, "rad")


def _lower_variable(runs: Sequence[Run]) -> tuple[str, str, float] | None:
    """The variable for the lower time plot: (name, axis label, scale factor)."""
    variables = set.intersection(*(set(r.samples.variables) for r in runs))
    if "phi" in variables:
        if shown_in_degrees(runs, "phi"):
            return "phi", "heading φ [deg]", 180 / np.pi
        return "phi", label(runs, "phi"), 1.0
    for name in ("v", "speed"):
        if name in variables:
            return name, label(runs, name), 1.0
    return None


def _plane_figure(fig: Figure, runs: Sequence[Run], ctx: _Context) -> None:
    lower = _lower_variable(runs)
    ratios = [max(1.0, 0.5 * len(ctx.modes[a])) for a in ctx.stepped] + ([2.2] if lower else [])
    if not ratios:
        _draw_plane(fig.add_subplot(), runs, ctx)
        return
    grid = fig.add_gridspec(len(ratios), 2, width_ratios=[1.25, 1], height_ratios=ratios)
    _draw_plane(fig.add_subplot(grid[:, 0]), runs, ctx)
    axes: list[Axes] = []
    for row, automaton in enumerate(ctx.stepped):
        axes.append(fig.add_subplot(grid[row, 1], sharex=axes[0] if axes else None))
        _draw_modes(axes[-1], runs, ctx, automaton)
    if lower:
        name, label, scale = lower
        ax = fig.add_subplot(grid[-1, 1], sharex=axes[0] if axes else None)
        for i, run in enumerate(runs):
            t, v = run.samples.time, run.samples[name] * scale
            _draw_coloured(ax, run, t, v, ctx, RUN_STYLES[i % len(RUN_STYLES)])
            _mark_failure(ax, run, t, v)
        ax.set_ylabel(label)
        ax.grid(True, alpha=0.3)
        if len(runs) > 1:
            ax.legend(handles=_run_handles(runs, False, failures=False), fontsize=8)
        axes.append(ax)
    _finish_time_axes(axes, runs, ctx)
    axes[0].set_title("Modes over time (grey lines: jumps)")


def _finish_time_axes(axes: list[Axes], runs: Sequence[Run], ctx: _Context | None = None) -> None:
    for ax in axes:
        _mark_jumps(ax, runs)
        ax.tick_params(labelbottom=ax is axes[-1])
        if ctx is not None and ctx.mark is not None:
            ax.axvline(ctx.mark[0], color="red", ls="--", lw=1.2, zorder=4)
    if ctx is not None and ctx.mark is not None:
        axes[0].annotate(
            ctx.mark[1], (ctx.mark[0], 1.0), xycoords=("data", "axes fraction"), xytext=(4, -12), textcoords="offset points",
            color="red", fontsize=9,
        )  # fmt: skip
    axes[-1].set_xlabel("time [s]")


def _groups(runs: Sequence[Run], chosen: Sequence[str] | None = None) -> list[list[str]]:
    """Variables per panel in the time layout (``chosen``, else every variable): one each, the
    ones beyond the cap together."""
    names = (
        list(dict.fromkeys(chosen))
        if chosen is not None
        else list(dict.fromkeys(v for run in runs for v in run.samples.variables))
    )
    if len(names) <= MAX_PANELS:
        return [[n] for n in names]
    return [[n] for n in names[: MAX_PANELS - 1]] + [names[MAX_PANELS - 1 :]]


def _draw_bands(ax: Axes, run: Run, ctx: _Context) -> None:
    if ctx.chosen not in run.samples.automata or len(ctx.modes[ctx.chosen]) < 2:
        return  # one mode: a band everywhere would say nothing
    for mode, a, b in _stretches(run.samples.time, run.samples.mode_of(ctx.chosen)):
        ax.axvspan(run.samples.time[a], run.samples.time[b], color=ctx.colours[ctx.chosen][mode], alpha=0.15, lw=0, zorder=0)


def _time_figure(fig: Figure, runs: Sequence[Run], ctx: _Context) -> None:
    groups = _groups(runs, ctx.variables)
    ratios = [2.0] * len(groups) + [max(1.0, 0.5 * len(ctx.modes[a])) for a in ctx.stepped]
    grid = fig.add_gridspec(max(len(ratios), 1), 1, height_ratios=ratios or [1])
    axes: list[Axes] = []
    palette = _palette("tab10")
    for row, group in enumerate(groups):
        ax = fig.add_subplot(grid[row], sharex=axes[0] if axes else None)
        _draw_bands(ax, runs[0], ctx)
        for i, run in enumerate(runs):
            for j, name in enumerate(n for n in group if n in run.samples.variables or n in run.samples.let_names):
                t, v = run.samples.time, run.samples[name]
                ax.plot(
                    t,
                    v,
                    color="black" if len(group) == 1 else palette[j % 10],
                    ls=RUN_STYLES[i % len(RUN_STYLES)],
                    lw=1.5,
                    label=name if i == 0 else None,
                )
                _mark_failure(ax, run, t, v)
        ax.set_ylabel(label(runs, group[0]) if len(group) == 1 else "other variables")
        ax.grid(True, alpha=0.3)
        if len(group) > 1:
            ax.legend(fontsize=8, ncol=2)
        axes.append(ax)
    for row, automaton in enumerate(ctx.stepped, start=len(groups)):
        axes.append(fig.add_subplot(grid[row], sharex=axes[0] if axes else None))
        _draw_modes(axes[-1], runs, ctx, automaton)
    if not axes:
        axes.append(fig.add_subplot(grid[0]))
    _finish_time_axes(axes, runs, ctx)
    band_note = f" (bands: run {_label(runs[0])})" if len(runs) > 1 else ""
    handles = _mode_handles(ctx, alpha=0.35) + _run_handles(runs, False)
    fig.legend(
        handles=handles,
        loc="outside lower center",
        fontsize=9,
        ncol=min(len(handles), 4),
        title=f"{ctx.chosen} mode{band_note} / runs" if ctx.chosen else "runs",
    )


# ---------------------------------------------------------------- ensembles

ENVELOPE_POINTS = 400  # the common time grid of an ensemble's envelope


def plot_ensemble(
    result,
    runs: Sequence[Run],
    path: str | os.PathLike,
    *,
    automata: Mapping[str, Sequence[str]],
    title: str,
    variables: Sequence[str] | None = None,
) -> None:
    """An ensemble (``simulate --sample N --plot``) drawn for what ensembles are for: the
    trajectories of ``runs`` (some of its runs, re-simulated with their samples) in the plane,
    coloured by mode, with the final states of all of ``result``'s runs; the envelope (min, median,
    max) of the chosen variables over time across ``runs``; a histogram of a final value over all
    runs. Failed runs are red. Written whole or not at all."""
    write_figure(path, lambda: ensemble_figure(result, runs, automata=automata, title=title, variables=variables))


def ensemble_figure(
    result, runs: Sequence[Run], *, automata: Mapping[str, Sequence[str]], title: str, variables: Sequence[str] | None = None
) -> Figure:
    """The Figure of ``plot_ensemble``."""
    if not runs:
        raise ValueError("no runs to plot")
    ctx = _context(runs, automata)
    names = list(result.variables)
    plane = variables is None and {"x", "y"} <= set(names)
    if variables is None:
        lower = _lower_variable(runs)
        variables = [lower[0]] if plane and lower else names[: min(3, len(names))]
    fig = Figure(figsize=(14, 8) if plane else (12, 3.0 + 2.2 * (len(variables) + 1)), layout="constrained")
    FigureCanvasAgg(fig)
    failed = ~result.ok
    if plane:
        grid = fig.add_gridspec(len(variables) + 1, 2, width_ratios=[1.25, 1])
        ax = fig.add_subplot(grid[:, 0])
        draw_picture(ax, runs)
        for run in runs:
            x, y = run.samples["x"], run.samples["y"]
            if run.ok:
                _draw_coloured(ax, run, x, y, ctx, "-")
            else:
                ax.plot(x, y, color="red", lw=1.2)
        ix, iy = names.index("x"), names.index("y")
        ax.plot(result.final[~failed, ix], result.final[~failed, iy], ".", color="black", ms=3, label="final states")
        if failed.any():
            ax.plot(result.final[failed, ix], result.final[failed, iy], ls="none", label="failed runs", **FAIL)
        ax.set_aspect("equal", adjustable="datalim")
        ax.set(xlabel=label(runs, "x"), ylabel=label(runs, "y"))
        ax.grid(True, alpha=0.3)
        ax.legend(handles=_mode_handles(ctx) + ax.get_legend_handles_labels()[0], fontsize=9, loc="best")
        ax.set_title(f"{len(runs)} trajectories (colour = {ctx.chosen} mode) and the final states of all {len(result):,} runs")
        cells = [grid[k, 1] for k in range(len(variables) + 1)]
    else:
        grid = fig.add_gridspec(len(variables) + 1, 1)
        cells = [grid[k, 0] for k in range(len(variables) + 1)]
    axes: list[Axes] = []
    for cell, name in zip(cells, variables):
        axes.append(fig.add_subplot(cell, sharex=axes[0] if axes else None))
        _draw_envelope(axes[-1], runs, name)
    for ax in axes:
        ax.tick_params(labelbottom=ax is axes[-1])
    if axes:
        axes[-1].set_xlabel("time [s]")
        axes[0].set_title(f"min - max and median of {len(runs)} runs (red: failed)", fontsize=11)
    hist = fig.add_subplot(cells[-1])
    _draw_final_histogram(hist, result, variables[0] if variables[0] in names else names[0], runs)
    fig.suptitle(title, fontsize=14)
    return fig


def _draw_envelope(ax: Axes, runs: Sequence[Run], name: str) -> None:
    end = max(float(r.samples.time[-1]) for r in runs if len(r.samples.time))
    grid = np.linspace(0.0, end, ENVELOPE_POINTS)
    rows = []
    for run in runs:
        t, v = run.samples.time, np.asarray(run.samples[name], dtype=float)
        if not len(t):
            continue
        # a run at rest keeps its last value after its end; a failed run has none after its failure
        rows.append(np.interp(grid, t, v, right=v[-1] if run.ok else np.nan))
        if not run.ok:
            ax.plot(t, v * (180 / np.pi if shown_in_degrees(runs, name) else 1.0), color="red", lw=1)
    values = np.array(rows)
    scale = 180 / np.pi if shown_in_degrees(runs, name) else 1.0
    with warnings.catch_warnings():  # instants after every run failed: no envelope there
        warnings.simplefilter("ignore", RuntimeWarning)
        lo, mid, hi = (np.nanmin(values, axis=0), np.nanmedian(values, axis=0), np.nanmax(values, axis=0))
    ax.fill_between(grid, lo * scale, hi * scale, color="tab:blue", alpha=0.25, lw=0, label="min - max")
    ax.plot(grid, mid * scale, color="tab:blue", lw=1.5, label="median")
    ax.set_ylabel("heading φ [deg]" if shown_in_degrees(runs, name) else label(runs, name))
    ax.grid(True, alpha=0.3)


def _draw_final_histogram(ax: Axes, result, name: str, runs: Sequence[Run]) -> None:
    j = list(result.variables).index(name)
    degrees = shown_in_degrees(runs, name)
    scale = 180 / np.pi if degrees else 1.0
    values = result.final[:, j] * scale
    ok = result.ok
    finite = np.isfinite(values)
    what = "heading φ [deg]" if degrees else label(runs, name)
    shift = 0.0
    if finite.any():
        centre = float(np.median(values[finite]))
        spread = float(np.ptp(values[finite]))
        if centre and spread < 1e-3 * abs(centre):  # a narrow spread far from 0: show the deviations
            shift = centre
            what = f"{what} - {centre:.9g}"
    shown = values[finite] - shift
    lo, hi = (float(shown.min()), float(shown.max())) if len(shown) else (0.0, 1.0)
    if not hi - lo > 1e-9 * max(1.0, abs(lo), abs(hi)):  # (about) one value: a bin around it
        lo, hi = lo - 0.5 * max(1.0, abs(lo)) * 1e-3, hi + 0.5 * max(1.0, abs(hi)) * 1e-3
    bins = np.linspace(lo, hi, 41).tolist()
    ax.hist(values[ok & finite] - shift, bins=bins, color="tab:blue", alpha=0.8, label="completed")
    if (~ok & finite).any():
        ax.hist(values[~ok & finite] - shift, bins=bins, color="red", alpha=0.8, label="failed")
    ax.ticklabel_format(axis="x", useOffset=False)
    ax.set_xlabel(f"final {what}, all {len(result):,} runs")
    ax.set_ylabel("runs")
    ax.legend(fontsize=8)
    ax.grid(True, alpha=0.3)
