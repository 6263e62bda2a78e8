"""Figures of experiment runs: metric distributions, parameter heat maps, simulation traces.

Needs the optional extra ``plot`` (``pip install "symid[plot]"``).  matplotlib is
imported inside the functions, and figures are drawn on the Agg canvas directly
(no pyplot), so the backend of the calling process is left alone and no figure
stays open.
"""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pandas as pd

from symid._utils._optional import require
from symid.experiments._report import PARAM, _groups, _samples, done_runs, group_label, quartiles

DIVERGED = "C3"


def require_matplotlib() -> None:
    """Raise ImportError naming the extra to install when matplotlib is missing."""
    require("matplotlib", "plots need")


def new_figure(width: float, height: float):
    require_matplotlib()
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(width, height), layout="constrained")
    FigureCanvasAgg(fig)
    return fig


def save_figure(fig, out_path) -> Path:
    path = Path(out_path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=120)
    return path


def spans_decades(values, decades: float = 2.0) -> bool:
    """True when all values are positive and max / min exceeds ``10**decades``."""
    values = values[np.isfinite(values)]
    return bool(values.size and values.min() > 0
                and np.log10(values.max() / values.min()) > decades)


def _tick(method, values) -> str:
    k = int(np.isinf(values).sum())
    text = f"{method}\n{values.size} runs"
    return text + (f"\n{k} diverged" if k else "")


def _top(finite, log: bool) -> tuple[float, float]:
    """Where diverged runs are drawn (above every finite value) and the axis top."""
    if log:
        finite = finite[finite > 0]
    lo, hi = (finite.min(), finite.max()) if finite.size else (1.0, 1.0)
    if log:
        ratio = max(hi / lo, 10.0)
        return hi * ratio ** 0.08, hi * ratio ** 0.13
    span = hi - lo if hi > lo else max(abs(hi), 1.0)
    return hi + 0.08 * span, hi + 0.13 * span


def _box(values, top) -> dict:
    """Box of the report's quartiles (infinities at ``top``), whiskers at the extremes."""
    q1, median, q3 = (min(q, top) for q in quartiles(values))
    low, high = (min(float(v), top) for v in (values.min(), values.max()))
    return {"med": median, "q1": q1, "q3": q3, "whislo": low, "whishi": high, "fliers": []}


def plot_distributions(frame, metric: str, out_path, by_value: str = "",
                       log: bool | None = None) -> Path:
    """Box plot and jittered points of one metric per method, for the runs of one group.

    Parameters
    ----------
    frame : pandas.DataFrame of shape (n_runs, n_columns)
        The runs of one group (e.g. one problem and variable); only done runs are drawn.
    metric : str
    out_path : str or Path
        Where the PNG goes (parent folders are created).
    by_value : str, default=""
        The group, for the title.
    log : bool, optional
        Log y axis.  Default: when the finite values are positive and span more than
        two decades.

    Returns
    -------
    Path
        Boxes span the quartiles of :func:`~symid.experiments._report.summary_table`
        (diverged runs included as the largest values), whiskers the extremes.
        Diverged (infinite) runs are drawn as triangles at the top edge and counted in
        the method's tick label.
    """
    samples = _samples(frame, metric)
    fig = new_figure(max(4.0, 1.4 * len(samples) + 1.5), 4.0)
    ax = fig.add_subplot()
    finite = np.concatenate([v[np.isfinite(v)] for v in samples.values()] or [np.empty(0)])
    log = spans_decades(finite) if log is None else log
    top, ceiling = _top(finite, log)
    boxes = [(p, _box(v, top)) for p, v in enumerate(samples.values(), 1) if v.size]
    if boxes:
        ax.bxp([b for _, b in boxes], positions=[p for p, _ in boxes], widths=0.5,
               showfliers=False, medianprops={"color": "black"})
    rng = np.random.default_rng(0)
    for p, values in enumerate(samples.values(), 1):
        ok, k = values[np.isfinite(values)], int(np.isinf(values).sum())
        ax.plot(p + rng.uniform(-0.15, 0.15, ok.size), ok, "o", ms=3.5, alpha=0.6,
                color=f"C{(p - 1) % 10}", zorder=3)
        ax.plot(p + rng.uniform(-0.15, 0.15, k), np.full(k, top), "^", ms=6,
                color=DIVERGED, clip_on=False, zorder=4)
    if any(np.isinf(v).any() for v in samples.values()):
        ax.axhline(top, color=DIVERGED, lw=0.6, ls=":", zorder=1)
        ax.text(0.01, top, "diverged", color=DIVERGED, fontsize=8, va="bottom",
                transform=ax.get_yaxis_transform())
    if log:
        ax.set_yscale("log")
    ax.set_ylim(top=ceiling)
    ax.set_xticks(range(1, len(samples) + 1), [_tick(m, v) for m, v in samples.items()])
    ax.set_xlim(0.4, len(samples) + 0.6)
    ax.set_ylabel(metric)
    ax.set_title(f"{metric}: {by_value}" if by_value else metric)
    return save_figure(fig, out_path)


def _sorted_unique(series) -> list:
    values = list(pd.unique(series.dropna()))
    try:
        return sorted(values)
    except TypeError:
        return sorted(values, key=str)


def _value_label(value) -> str:
    if isinstance(value, float | np.floating) and float(value).is_integer():
        return str(int(value))
    return f"{value:.3g}" if isinstance(value, float | np.floating) else str(value)


def _median_grid(frame, x, y, metric):
    """Median of ``metric`` per cell, shape (n_y, n_x), with the sorted x and y values."""
    done = done_runs(frame)
    xs, ys = _sorted_unique(done[x]), _sorted_unique(done[y])
    grid = np.full((len(ys), len(xs)), np.nan)
    for (xv, yv), cell in done.groupby([x, y], sort=False):
        values = pd.to_numeric(cell[metric], errors="coerce").to_numpy(float, na_value=np.nan)
        grid[ys.index(yv), xs.index(xv)] = quartiles(values[~np.isnan(values)])[1]
    return grid, xs, ys


def _norm(grid):
    from matplotlib.colors import LogNorm, Normalize

    good = grid[np.isfinite(grid) & (grid > 0)]
    if not good.size:
        finite = grid[np.isfinite(grid)]
        return Normalize(*(finite.min(), finite.max()) if finite.size else (0.0, 1.0))
    lo, hi = good.min(), good.max()
    return LogNorm(lo, hi if hi > lo else lo * 10.0)


def plot_heatmap(frame, x: str, y: str, metric: str, out_path, title: str | None = None) -> Path:
    """Median of a metric over the runs of every ``(x, y)`` cell, on a log colour scale.

    Parameters
    ----------
    frame : pandas.DataFrame of shape (n_runs, n_columns)
        The runs of one method, problem and variable (runs of every method in the
        frame are pooled).  Only done runs count.
    x, y : str
        Columns whose values make the cells, e.g. ``"param:n_features"`` and
        ``"param:n_train"``.
    metric : str
    out_path : str or Path
    title : str, optional
        Default ``"median {metric}"``.

    Returns
    -------
    Path
        Cells show the median in 3 significant digits, "diverged" when infinite and a
        dash when the cell has no runs.  Without positive values the scale is linear.
    """
    require_matplotlib()
    import matplotlib
    from matplotlib.colors import LogNorm

    grid, xs, ys = _median_grid(frame, x, y, metric)
    fig = new_figure(1.1 * len(xs) + 2.5, 0.7 * len(ys) + 1.8)
    ax = fig.add_subplot()
    norm = _norm(grid)
    cmap = matplotlib.colormaps["viridis"].with_extremes(bad="0.85")
    hidden = ~np.isfinite(grid) | ((grid <= 0) if isinstance(norm, LogNorm) else False)
    shown = np.ma.masked_where(hidden, grid)
    image = ax.imshow(shown, norm=norm, cmap=cmap, origin="lower", aspect="auto")
    for (i, j), value in np.ndenumerate(grid):
        text = "\u2013" if np.isnan(value) else "diverged" if np.isinf(value) else f"{value:.3g}"
        dark = np.isfinite(value) and value > 0 and norm(value) < 0.5
        ax.text(j, i, text, ha="center", va="center", fontsize=8,
                color="white" if dark else "black")
    ax.set_xticks(range(len(xs)), [_value_label(v) for v in xs])
    ax.set_yticks(range(len(ys)), [_value_label(v) for v in ys])
    ax.set_xlabel(x.removeprefix(PARAM))
    ax.set_ylabel(y.removeprefix(PARAM))
    ax.set_title(title or f"median {metric}")
    fig.colorbar(image, ax=ax, label=metric)
    return save_figure(fig, out_path)


def _reference_limits(t_y, widen: float = 1.0) -> tuple[float, float] | None:
    y = t_y[1][np.isfinite(t_y[1])]
    if not y.size:
        return None
    span = widen * max(float(y.max() - y.min()), 1e-12)
    return (float(y.min()) - span, float(y.max()) + span)


def plot_traces(traces: dict[str, tuple], out_path, ylabel: str = "",
                title: str | None = None) -> Path:
    """Lines of ``y`` over ``t``; the first trace (the measured one) as the reference.

    Parameters
    ----------
    traces : dict of str to (t, y)
        Label to arrays of shape (n_k,) each.  The first is drawn as a thick grey
        reference line, the others (model simulations) on top.
    out_path : str or Path
    ylabel : str, default=""
    title : str, optional

    Returns
    -------
    Path
        The y axis is limited to the reference range widened by its span on each side,
        so a diverging simulation does not flatten the others.
    """
    if not traces:
        raise ValueError("plot_traces needs at least one trace")
    arrays = {}
    for label, (t, y) in traces.items():
        t, y = np.asarray(t, float).ravel(), np.asarray(y, float).ravel()
        if t.shape != y.shape:
            raise ValueError(f"trace {label!r}: {t.size} times but {y.size} values")
        arrays[label] = (t, y)
    fig = new_figure(7.0, 3.5)
    ax = fig.add_subplot()
    for i, (label, (t, y)) in enumerate(arrays.items()):
        style = ({"color": "0.35", "lw": 2.2, "zorder": 2} if i == 0
                 else {"color": f"C{(i - 1) % 10}", "lw": 1.2, "zorder": 3})
        ax.plot(t, y, label=label, **style)
    limits = _reference_limits(next(iter(arrays.values())))
    low, high = ax.get_ylim()
    if limits is not None and (low < limits[0] or high > limits[1]):
        ax.set_ylim(max(low, limits[0]), min(high, limits[1]))
    ax.set_xlabel("time [s]")
    ax.set_ylabel(ylabel)
    ax.legend(fontsize=8, loc="best")
    ax.set_title(title or "")
    return save_figure(fig, out_path)


def slug(text) -> str:
    return re.sub(r"[^A-Za-z0-9._-]+", "_", str(text)).strip("_") or "all"


def distribution_plots(frame, by, metrics, plot_dir) -> list[tuple[str, Path]]:
    """:func:`plot_distributions` per group and metric with runs, into ``plot_dir``.

    Returns
    -------
    list of (str, Path)
        The group and metric as a label, and the PNG written.
    """
    written, seen = [], set()
    for key, group in _groups(frame, by):
        for metric in metrics:
            if not any(v.size for v in _samples(group, metric).values()):
                continue
            name = slug("_".join([*(str(k) for k in key), metric]))
            while name in seen:
                name += "_"
            seen.add(name)
            path = plot_distributions(group, metric, plot_dir / f"{name}.png",
                                      by_value=group_label(by, key))
            written.append((f"{group_label(by, key)}: {metric}", path))
    return written


def _axes_limits(ax, reference, widen: float = 1.0) -> None:
    """Limit the y axis to ``reference``'s range widened by ``widen`` spans (see plot_traces)."""
    limits = _reference_limits(reference, widen)
    low, high = ax.get_ylim()
    if limits is not None and (low < limits[0] or high > limits[1]):
        ax.set_ylim(max(low, limits[0]), min(high, limits[1]))


def plot_trace_grid(panels: dict, out_path, title: str | None = None,
                    last: float | None = None, hline: float | None = None,
                    widen: float = 1.0) -> Path:
    """A grid of trace panels (Figs. 9 and 10 of Kubalik et al. 2021).

    Parameters
    ----------
    panels : dict of (str, str) to dict of str to (t, y)
        ``(row, column)`` -> traces as for :func:`plot_traces` (the first, measured
        one is the grey reference).  Rows and columns keep their order of first
        appearance; the row names label the y axes, the column names the titles.
    out_path : str or Path
    title : str, optional
    last : float, optional
        Show only the last ``last`` seconds of every trace (Fig. 10: 1.5 s).
    hline : float, optional
        A dashed horizontal line (e.g. the rest position ``y = 0``).
    widen : float, default=1.0
        The y axis of a panel spans at most the reference's range widened by ``widen``
        times its span on each side (a diverging simulation does not flatten the others).

    Returns
    -------
    Path
        A label keeps its colour in every panel; one legend for all of them.
    """
    if not panels:
        raise ValueError("plot_trace_grid needs at least one panel")
    rows = list(dict.fromkeys(r for r, _ in panels))
    cols = list(dict.fromkeys(c for _, c in panels))
    firsts = {next(iter(traces)) for traces in panels.values() if traces}
    labels = [lb for traces in panels.values() for lb in list(traces)[1:] if lb not in firsts]
    colors = {lb: f"C{i % 10}" for i, lb in enumerate(dict.fromkeys(labels))}
    fig = new_figure(3.6 * len(cols) + 0.6, 2.6 * len(rows) + 0.9)
    axes = fig.subplots(len(rows), len(cols), squeeze=False)
    legend: dict[str, object] = {}   # label -> its first line
    for (r, c), traces in panels.items():
        ax = axes[rows.index(r)][cols.index(c)]
        reference = None
        for i, (label, (t, y)) in enumerate(traces.items()):
            t, y = np.asarray(t, float).ravel(), np.asarray(y, float).ravel()
            if last is not None and t.size:
                keep = t >= t[-1] - last
                t, y = t[keep], y[keep]
            style = ({"color": "0.35", "lw": 2.2, "zorder": 2} if i == 0
                     else {"color": colors.get(label, "C0"), "lw": 1.2, "zorder": 3})
            (line,) = ax.plot(t, y, label=label, **style)
            legend.setdefault(label, line)
            reference = (t, y) if i == 0 else reference
        if hline is not None:
            ax.axhline(hline, color="k", lw=0.7, ls="--", zorder=1)
        if reference is not None:
            _axes_limits(ax, reference, widen)
        ax.set_title(str(c), fontsize=9)
        ax.set_ylabel(str(r))
        ax.set_xlabel("time [s]")
    fig.legend(list(legend.values()), list(legend), loc="outside lower center",
               ncols=min(len(legend), 5), fontsize=8)
    if title:
        fig.suptitle(title, fontsize=10)
    return save_figure(fig, out_path)


def _log_floor(values) -> float:
    """Where zeros go on a log axis: a decade below the smallest positive value."""
    positive = values[np.isfinite(values) & (values > 0)]
    return float(positive.min()) / 10.0 if positive.size else 1e-12


def plot_pool_scatter(pools: dict, out_path, title: str | None = None,
                      xlabel: str = "validation RMSE_sim",
                      ylabel: str = "validation C_c") -> Path:
    """Models of several pools in the (RMSE_sim, C_c) plane, log-log (Fig. 8).

    Parameters
    ----------
    pools : dict of str to (x, y)
        Label to arrays of shape (n,) each (e.g. every final model of 50 runs).  Each
        pool's median-median point (median x, median y) is drawn as a red marker.
    out_path : str or Path
    title : str, optional

    Returns
    -------
    Path
        Zeros (a model without violation) are drawn a decade below the smallest positive
        value; diverged models (infinite x) are left out and counted in the legend.
    """
    fig = new_figure(5.5, 4.2)
    ax = fig.add_subplot()
    arrays = {k: (np.asarray(x, float).ravel(), np.asarray(y, float).ravel())
              for k, (x, y) in pools.items()}
    every_y = np.concatenate([y for _, y in arrays.values()] or [np.empty(0)])
    floor = _log_floor(every_y)
    colors = ("tab:green", "tab:blue", "tab:orange", "tab:purple")
    markers = ("o", "s", "D", "^")
    for i, (label, (x, y)) in enumerate(arrays.items()):
        ok = np.isfinite(x) & np.isfinite(y)
        shown_y = np.where(y[ok] > 0, y[ok], floor)
        k = int((~ok).sum())
        ax.scatter(x[ok], shown_y, s=9, alpha=0.45, color=colors[i % 4],
                   label=f"{label} ({ok.sum()} models" + (f", {k} diverged)" if k else ")"))
        if ok.any():
            mx, my = quartiles(x[ok])[1], quartiles(y[ok])[1]
            ax.scatter([mx], [my if my > 0 else floor], s=70, color="red",
                       marker=markers[i % 4], edgecolor="black", zorder=5,
                       label=f"{label}: median-median")
    positive_x = np.concatenate([x[np.isfinite(x) & (x > 0)] for x, _ in arrays.values()]
                                or [np.empty(0)])
    if positive_x.size:
        ax.set_xscale("log")
    if np.any(every_y[np.isfinite(every_y)] > 0):
        ax.set_yscale("log")
        ax.axhline(floor, color="0.6", lw=0.6, ls=":")
        ax.text(0.01, floor, "C_c = 0", color="0.4", fontsize=7, va="bottom",
                transform=ax.get_yaxis_transform())
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    ax.legend(fontsize=7, loc="best")
    ax.set_title(title or "")
    return save_figure(fig, out_path)
