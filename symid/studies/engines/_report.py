"""The SNGP vs MGGP comparison (``symid reproduce sngp-vs-mggp``): its table and figure.

The runs are ordinary experiment runs (one problem, method, variable and seed each);
this module condenses them into what the comparison asks for.  Each run's one-step
test RMSE is the mean over the problem's test sets that measure it, its RMSE_sim the
mean over those that simulate (infinite when any simulation diverged), and the table
gives per problem and variable the median over runs of both, of the model complexity
(nodes of the feature trees) and of the fit time (the model's ``fit`` alone, without
data generation and measures), with the MGGP / SNGP ratio of the medians.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd

from symid.experiments import (
    done_runs,
    markdown_table,
    new_figure,
    quartiles,
    save_figure,
    spans_decades,
)

QUANTITIES = {"rmse": "test RMSE", "rmse_sim": "RMSE_sim", "complexity": "complexity",
              "train_s": "fit time (s)"}
"""The compared quantities: column -> label."""


def _mean_of(frame: pd.DataFrame, columns) -> pd.Series:
    """Row-wise mean of the ``columns`` a run has (NaN when it has none; inf stays)."""
    present = [c for c in columns if c in frame.columns]
    if not present:
        return pd.Series(np.nan, index=frame.index)
    values = frame[present].apply(pd.to_numeric, errors="coerce")
    return values.mean(axis=1, skipna=True)


def engine_frame(frame: pd.DataFrame, rmse_columns, sim_columns) -> pd.DataFrame:
    """One row per done run: problem, variable, method, seed and the four quantities."""
    done = done_runs(frame)
    out = done[["problem", "variable", "method", "seed"]].copy()
    out["rmse"] = _mean_of(done, rmse_columns)
    out["rmse_sim"] = _mean_of(done, sim_columns)
    for name in ("complexity", "train_s"):
        out[name] = (pd.to_numeric(done[name], errors="coerce") if name in done.columns
                     else np.nan)
    return out.reset_index(drop=True)


def _median(values) -> float:
    values = np.asarray(values, float)
    values = values[~np.isnan(values)]
    return quartiles(values)[1] if values.size else float("nan")


def _cell(values) -> str:
    values = np.asarray(values, float)
    values = values[~np.isnan(values)]
    if not values.size:
        return "-"
    q1, med, q3 = quartiles(values)
    return f"{med:.3g} [{q1:.3g}, {q3:.3g}]"


def comparison_table(engines: pd.DataFrame, methods=("SNGP", "MGGP")) -> pd.DataFrame:
    """Median [IQR] of every quantity per problem, variable and method, and the ratio.

    The ``ratio`` rows give ``median(methods[1]) / median(methods[0])`` per quantity.
    """
    rows = []
    for (problem, variable), group in engines.groupby(["problem", "variable"], sort=False):
        medians = {}
        for method in methods:
            runs = group[group["method"] == method]
            if runs.empty:
                continue
            medians[method] = {q: _median(runs[q]) for q in QUANTITIES}
            rows.append({"problem": problem, "variable": variable, "method": method,
                         "runs": len(runs), **{QUANTITIES[q]: _cell(runs[q])
                                               for q in QUANTITIES}})
        if len(medians) == len(methods):
            a, b = (medians[m] for m in methods)
            rows.append({"problem": problem, "variable": variable,
                         "method": f"{methods[1]} / {methods[0]}", "runs": "",
                         **{QUANTITIES[q]: _ratio(b[q], a[q]) for q in QUANTITIES}})
    return pd.DataFrame(rows)


def _ratio(b: float, a: float) -> str:
    if not (np.isfinite(a) and np.isfinite(b)) or a == 0:
        return "-"
    return f"{b / a:.3g}"


def plot_comparison(engines: pd.DataFrame, out_path, methods=("SNGP", "MGGP")) -> Path:
    """One panel per quantity and (problem, variable): the methods' runs side by side."""
    groups = list(engines.groupby(["problem", "variable"], sort=False))
    fig = new_figure(2.2 * max(1, len(groups)) + 1.0, 2.3 * len(QUANTITIES))
    axes = fig.subplots(len(QUANTITIES), max(1, len(groups)), squeeze=False)
    for col, ((problem, variable), group) in enumerate(groups):
        for row, (quantity, label) in enumerate(QUANTITIES.items()):
            ax = axes[row, col]
            data = [np.asarray(group.loc[group["method"] == m, quantity], float)
                    for m in methods]
            finite = [d[np.isfinite(d)] for d in data]
            ax.boxplot([d if d.size else [np.nan] for d in finite], widths=0.5,
                       showfliers=False, medianprops={"color": "black"})
            rng = np.random.default_rng(0)
            for p, d in enumerate(finite, 1):
                ax.plot(p + rng.uniform(-0.15, 0.15, d.size), d, "o", ms=3, alpha=0.6,
                        color=f"C{p - 1}")
            diverged = [int(np.isinf(d).sum()) for d in data]
            ticks = [m + (f"\n({k} div.)" if k else "") for m, k in zip(methods, diverged,
                                                                        strict=True)]
            ax.set_xticks(range(1, len(methods) + 1), ticks, fontsize=8)
            if spans_decades(np.concatenate(finite), 1.0):
                ax.set_yscale("log")
            if row == 0:
                ax.set_title(f"{problem}: {variable}", fontsize=9)
            if col == 0:
                ax.set_ylabel(label)
    return save_figure(fig, out_path)


def engines_report(store, experiment, out_dir, frame=None) -> list:
    """Write ``sngp-vs-mggp.md`` (the comparison table) and ``sngp-vs-mggp.png``."""
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    frame = store.frame(experiment.name) if frame is None else frame
    if frame.empty:
        return []
    hints = experiment.report
    engines = engine_frame(frame, hints.get("rmse", ()), hints.get("rmse_sim", ()))
    if engines.empty:
        return []
    methods = tuple(m.name for m in experiment.methods)
    table = comparison_table(engines, methods)
    path = out_dir / "sngp-vs-mggp.md"
    path.write_text(
        f"# {experiment.name}: {experiment.description}\n\n"
        "Median [first quartile, third quartile] over runs; test RMSE is the one-step "
        "RMSE averaged over the problem's test sets, RMSE_sim the free-run simulation "
        "error averaged likewise (inf: a simulation diverged), complexity the nodes of "
        "the model's feature trees, fit time the wall time of the model's fit alone.  The "
        "ratio rows divide the medians.\n\n" + markdown_table(table) + "\n")
    paths = [path]
    try:
        paths.append(plot_comparison(engines, out_dir / "sngp-vs-mggp.png", methods))
    except ImportError:   # matplotlib is optional: the table stands alone
        pass
    return paths
