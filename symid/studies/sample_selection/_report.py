"""The sample-selection study's report: curves, samples needed, their ratios."""

from __future__ import annotations

import json
from collections.abc import Sequence
from pathlib import Path

import numpy as np
import pandas as pd

from symid.experiments import DASH, markdown_table, new_figure, quartiles, save_figure, slug
from symid.studies.sample_selection._run import _steps, method_key, method_label


# ------------------------------------------------------------------ curves
def selection_curves(records) -> pd.DataFrame:
    """Test RMSE against training-set size: median and IQR over runs.

    Returns
    -------
    DataFrame
        Columns ``problem, variable, method, n_train, runs, median, q1, q3``; a model
        with non-finite output counts as the largest error.
    """
    steps = _steps(records)
    keys = ["problem", "variable", "method", "n_train"]
    rows = []
    for key, group in steps.groupby(keys, sort=False):
        q1, med, q3 = quartiles(group["test_rmse"].to_numpy(float))
        rows.append({**dict(zip(keys, key, strict=True)), "runs": len(group),
                     "median": med, "q1": q1, "q3": q3})
    out = pd.DataFrame(rows, columns=[*keys, "runs", "median", "q1", "q3"])
    order = {c: {v: i for i, v in enumerate(dict.fromkeys(out[c]))} for c in keys[:3]}
    return out.sort_values(keys, key=lambda col: col.map(order[col.name]) if col.name in order
                           else col, kind="stable", ignore_index=True)


def _number(x) -> str:
    return DASH if x is None or np.isnan(x) else ("diverged" if np.isinf(x) else f"{x:.3g}")


def curves_table(curves: pd.DataFrame, at=None) -> pd.DataFrame:
    """Median [q1, q3] test RMSE per (variable, method) at training-set sizes ``at``.

    ``at`` defaults to five sizes spread over those of the curves; a cell shows the
    curve at the largest size not above the column's.
    """
    sizes = np.sort(curves["n_train"].unique())
    if at is None:
        at = sizes[np.unique(np.linspace(0, len(sizes) - 1, min(5, len(sizes))).astype(int))]
    rows = []
    for (problem, variable, method), c in curves.groupby(["problem", "variable", "method"],
                                                          sort=False):
        row = {"problem": problem, "variable": variable, "method": method_label(method)}
        for n in at:
            below = c[c["n_train"] <= n]
            last = below.iloc[-1] if len(below) else None
            row[f"n = {int(n)}"] = DASH if last is None else (
                f"{_number(last['median'])} [{_number(last['q1'])}, {_number(last['q3'])}]")
        rows.append(row)
    return pd.DataFrame(rows)


def plot_selection_curves(curves: pd.DataFrame, out_path, problem: str | None = None,
                          log: bool = True) -> Path:
    """One panel per variable: median test RMSE of each method vs training-set size,
    with the interquartile range shaded."""
    if problem is not None:
        curves = curves[curves["problem"] == problem]
    variables = list(dict.fromkeys(curves["variable"]))
    if not variables:
        raise ValueError("plot_selection_curves: no curves to plot")
    cols = min(3, len(variables))
    rows = -(-len(variables) // cols)
    fig = new_figure(4.2 * cols, 3.2 * rows)
    for k, variable in enumerate(variables):
        ax = fig.add_subplot(rows, cols, k + 1)
        for i, (method, c) in enumerate(curves[curves["variable"] == variable].groupby(
                "method", sort=False)):
            n = c["n_train"].to_numpy()
            ax.plot(n, c["median"], color=f"C{i}", label=method_label(method))
            ax.fill_between(n, c["q1"], c["q3"], color=f"C{i}", alpha=0.2, lw=0)
        ax.set_yscale("log" if log else "linear")
        ax.set_title(variable)
        ax.set_xlabel("training samples")
        ax.set_ylabel("test RMSE")
        if k == 0:
            ax.legend(fontsize=7)
    return save_figure(fig, out_path)


# ------------------------------------------------------------------ samples needed
def _first_reach(steps: pd.DataFrame, threshold: dict) -> dict:
    """Per variable and ``all``: the first training-set size with RMSE below threshold."""
    out = {}
    for v, s in steps.groupby("variable", sort=False):
        hit = s[s["test_rmse"] < threshold[v]]
        out[v] = float(hit["n_train"].min()) if len(hit) else np.inf
    below = steps.assign(ok=[r < threshold[v] for r, v in zip(
        steps["test_rmse"], steps["variable"], strict=True)])
    per_it = below.groupby("iteration").agg(ok=("ok", "all"), n=("n_train", "max"))
    out["all"] = float(per_it.loc[per_it["ok"], "n"].min()) if per_it["ok"].any() else np.inf
    return out


def _needed_values(records, thresholds: dict | None = None) -> dict:
    """``{(problem, variable, method): {"threshold": t, "values": [n per run]}}``."""
    steps = _steps(records)
    rows: dict[tuple, dict] = {}
    for r in records:
        limit = (thresholds or {}).get(r["problem"], r["thresholds"])
        method = method_key(r)
        mine = steps[(steps["problem"] == r["problem"]) & (steps["method"] == method)
                     & (steps["seed"] == r["seed"])]
        for v, n in _first_reach(mine, limit).items():
            key = (r["problem"], v, method)
            rows.setdefault(key, {"threshold": limit.get(v, np.nan), "values": []})
            rows[key]["values"].append(n)
    return rows


def samples_needed(records, thresholds: dict | None = None) -> pd.DataFrame:
    """Training samples at which the test RMSE first drops below a threshold.

    Parameters
    ----------
    records : sequence of dict
        :func:`run_selection` records.
    thresholds : dict of str to dict of str to float, optional
        ``{problem: {variable: threshold}}``; default: each record's own thresholds.
        Variable ``all`` is the first iteration in which every variable is below its
        threshold (counted as the largest training set of that iteration).

    Returns
    -------
    DataFrame
        Columns ``problem, variable, method, threshold, runs, reached, median, q1, q3``;
        a run that never gets below counts as ``inf`` (so the median is ``inf`` when
        fewer than half of the runs reach the threshold).
    """
    out = []
    for (problem, variable, method), item in _needed_values(records, thresholds).items():
        values = np.asarray(item["values"], float)
        q1, med, q3 = quartiles(values)
        out.append({"problem": problem, "variable": variable, "method": method,
                    "threshold": item["threshold"], "runs": values.size,
                    "reached": int(np.isfinite(values).sum()), "median": med, "q1": q1,
                    "q3": q3})
    return pd.DataFrame(out, columns=["problem", "variable", "method", "threshold", "runs",
                                      "reached", "median", "q1", "q3"])


def _median_ratio(a, b, axis=-1):
    """``median(a) / median(b)`` along ``axis``: 0 when only ``b``'s median is ``inf``,
    ``inf`` when only ``a``'s is, NaN when both are."""
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.median(a, axis=axis) / np.median(b, axis=axis)


def _interval(a, b, confidence, n_resamples, seed) -> tuple[float, float]:
    """Percentile interval of the bootstrap distribution of :func:`_median_ratio`.

    The quantiles are order statistics (no interpolation), so a distribution holding
    ``inf`` (resamples whose reference median never gets there) keeps finite bounds where
    it can; resamples where both medians are ``inf`` (ratio undefined) are left out.
    """
    import warnings

    from scipy.stats import DegenerateDataWarning, bootstrap

    # all runs alike is a valid (zero-width) case; scipy's spread of a distribution that
    # holds inf is NaN, which this interval does not use
    with warnings.catch_warnings(), np.errstate(invalid="ignore"):
        warnings.simplefilter("ignore", DegenerateDataWarning)
        dist = bootstrap((a, b), _median_ratio, vectorized=True, paired=False,
                         n_resamples=n_resamples, method="percentile",
                         rng=np.random.default_rng(seed)).bootstrap_distribution
    dist = dist[~np.isnan(dist)]
    if dist.size == 0:
        return (np.nan, np.nan)
    tail = (1.0 - confidence) / 2.0
    return (float(np.quantile(dist, tail, method="inverted_cdf")),
            float(np.quantile(dist, 1.0 - tail, method="inverted_cdf")))


def samples_ratio(records, reference: str | Sequence[str] = "random", variable: str = "all",
                  thresholds: dict | None = None, confidence: float = 0.95,
                  n_resamples: int = 2000, seed: int = 0) -> pd.DataFrame:
    """Samples needed by each method relative to a reference method, with a bootstrap
    confidence interval over runs.

    The ratio is ``median(method) / median(reference)`` of :func:`samples_needed`'s
    per-run counts (a run that never reaches the threshold counts as ``inf``).  Its
    interval is the percentile bootstrap of that ratio (``scipy.stats.bootstrap``), the
    runs of the two methods resampled independently (:func:`_interval`): how far the
    ratio could move with other runs of the same study.

    Parameters
    ----------
    records : sequence of dict
        :func:`run_selection` records.
    reference : str or sequence of str, default="random"
        The :func:`method_key` the others are compared with (several: rows for each).
    variable : str, default="all"
        A modelled variable, or ``all`` (every variable below its threshold).
    thresholds : dict, optional
        As in :func:`samples_needed`.
    confidence : float, default=0.95
    n_resamples : int, default=2000
    seed : int, default=0
        Seeds the resampling (the interval is reproducible).

    Returns
    -------
    DataFrame
        Columns ``problem, method, reference, runs, reference_runs, ratio, low, high``
        (``low``/``high`` NaN when a method has fewer than two runs); no row for a
        problem without runs of ``reference``.
    """
    if not 0.0 < confidence < 1.0:
        raise ValueError(f"samples_ratio: confidence must be in (0, 1), got {confidence!r}")
    values = _needed_values(records, thresholds)
    rows = []
    for ref_key in [reference] if isinstance(reference, str) else list(reference):
        for (problem, var, method), item in values.items():
            ref = values.get((problem, var, ref_key))
            if var != variable or method == ref_key or ref is None:
                continue
            a, b = np.asarray(item["values"], float), np.asarray(ref["values"], float)
            low = high = np.nan
            if a.size > 1 and b.size > 1:
                low, high = _interval(a, b, confidence, n_resamples, seed)
            rows.append({"problem": problem, "method": method, "reference": ref_key,
                         "runs": a.size, "reference_runs": b.size,
                         "ratio": float(_median_ratio(a, b)), "low": low, "high": high})
    return pd.DataFrame(rows, columns=["problem", "method", "reference", "runs",
                                       "reference_runs", "ratio", "low", "high"])


def samples_table(needed: pd.DataFrame) -> str:
    """Markdown of :func:`samples_needed`: ``median [q1, q3] (reached/runs)``."""
    def cell(row):
        if np.isinf(row["median"]):
            return f"not reached ({row['reached']}/{row['runs']} reached)"
        q = [("not reached" if np.isinf(x) else f"{x:.0f}") for x in (row["q1"], row["q3"])]
        return f"{row['median']:.0f} [{q[0]}, {q[1]}] ({row['reached']}/{row['runs']})"
    table = pd.DataFrame({
        "problem": needed["problem"], "variable": needed["variable"],
        "threshold": [DASH if np.isnan(t) else f"{t:.3g}" for t in needed["threshold"]],
        "method": [method_label(m) for m in needed["method"]],
        "samples needed": [cell(r) for _, r in needed.iterrows()]})
    return markdown_table(table)


REFERENCES = ("random", "sequential")
"""The uninformed methods the report compares the others with (:func:`samples_ratio`)."""


def ratio_table(ratios: pd.DataFrame) -> str:
    """Markdown of :func:`samples_ratio` rows: ``ratio [low, high]`` per method
    (``not reached`` when the method's median run never gets below the threshold)."""
    def number(x):
        return DASH if np.isnan(x) else ("inf" if np.isinf(x) else f"{x:.2f}")

    def cell(r, lo, hi):
        if np.isinf(r):
            return "not reached" + ("" if np.isinf(lo) else f" [{number(lo)}, {number(hi)}]")
        return f"{number(r)} [{number(lo)}, {number(hi)}]"
    table = pd.DataFrame({
        "problem": ratios["problem"],
        "method": [method_label(m) for m in ratios["method"]],
        "reference": [method_label(m) for m in ratios["reference"]],
        "ratio": [cell(*v) for v in zip(ratios["ratio"], ratios["low"], ratios["high"],
                                         strict=True)],
        "runs": [f"{a} / {b}" for a, b in zip(ratios["runs"], ratios["reference_runs"],
                                              strict=True)]})
    return markdown_table(table)


def selection_markdown(records, out_dir=None, at=None) -> str:
    """The study's report: per problem the curves table, the samples-needed table and,
    with ``out_dir``, the curve figure (written there)."""
    curves = selection_curves(records)
    needed = samples_needed(records)
    all_ratios = samples_ratio(records, reference=REFERENCES)
    parts = ["# Sample selection (Derner et al., \"Model Learning with Sample Selection\")"]
    for problem in dict.fromkeys(curves["problem"]):
        parts.append(f"\n## {problem}\n\nTest RMSE of the best of the n_r models, "
                     "median [q1, q3] over runs, by training-set size.\n")
        parts.append(markdown_table(curves_table(curves[curves["problem"] == problem], at)))
        parts.append("\nSamples needed: first training-set size with test RMSE below the "
                     "threshold (runs that never reach it count as not reached).\n")
        parts.append(samples_table(needed[needed["problem"] == problem]))
        ratios = all_ratios[all_ratios["problem"] == problem]
        if len(ratios):
            parts.append("\nSamples needed until every variable is below its threshold, "
                         "relative to an uninformed method: ratio of the medians "
                         "[95 % bootstrap interval over runs]; 0 when the "
                         "reference's median run never gets there.\n")
            parts.append(ratio_table(ratios))
        if out_dir is not None:
            path = plot_selection_curves(curves, Path(out_dir) / f"curves-{slug(problem)}.png",
                                         problem)
            parts.append(f"\n![{problem}]({path.name})")
    return "\n".join(parts) + "\n"




def sampling_report(store, experiment, out_dir, plots: bool = True, frame=None) -> list[Path]:
    """Write ``sample-selection.md`` (curves and samples-needed tables) and the curve plots."""
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    frame = store.frame(experiment.name) if frame is None else frame
    done = frame[(frame["status"] == "done") & frame.get("record", pd.Series(dtype=str)).notna()]
    records = []
    for name, text in zip(done["problem"], done.get("record", []), strict=False):
        record = json.loads(text)
        record["problem"] = name      # the experiment's problem (drone-noisy, not drone)
        records.append(record)
    if not records:
        return []
    text = selection_markdown(records, out_dir if plots else None)
    path = out_dir / "sample-selection.md"
    path.write_text(text)
    return [path, *sorted(out_dir.glob("curves-*.png"))]
