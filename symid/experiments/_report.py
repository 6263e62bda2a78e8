"""Summaries of many independent runs: medians, quartiles and rank-sum tests.

The input is a table with one row per run (columns ``experiment, problem, method,
variable, seed, status, wall_s``, one numeric column per metric and parameter
columns prefixed ``param:``).  Following Kubalik, Derner & Babuska (2021, Sec. 5.5)
the methods of each group (by default a problem and a state variable) are compared
by the median of every metric over their runs, and pairwise by the two-sided
Wilcoxon rank-sum test at the 5 % level.

Only runs with ``status == "done"`` are used; missing values (NaN) are dropped.
Infinite values (a diverged free run) are kept: they count as ``n_diverged`` and
enter the rank test as the largest values, so a method that often diverges ranks
as the worst.
"""

from __future__ import annotations

import itertools

import numpy as np
import pandas as pd
from scipy.stats import ranksums

FIXED = ("experiment", "problem", "method", "variable", "seed", "status")
# with the run store's bookkeeping columns (``finished_at`` is a number too)
NOT_METRICS = frozenset(FIXED) | {"wall_s", "cpu_s", "key", "spec_hash", "host", "finished_at",
                                  "error"}
PARAM = "param:"
STATS = ("median", "q1", "q3", "n", "n_diverged", "best", "significant")
DAGGER = "\u2020"
DASH = "\u2013"


def metric_columns(frame) -> list[str]:
    """The numeric columns of ``frame`` that hold metrics.

    Every numeric (not boolean) column that is not one of :data:`FIXED`, not
    ``wall_s``/``cpu_s``, not a bookkeeping column of the run store (``key``,
    ``spec_hash``, ``host``, ``finished_at``, ``error``) and not a ``param:`` column.
    """
    return [str(c) for c in frame.columns
            if str(c) not in NOT_METRICS and not str(c).startswith(PARAM)
            and pd.api.types.is_numeric_dtype(frame[c])
            and not pd.api.types.is_bool_dtype(frame[c])]


def check_columns(frame, by, metrics=None) -> tuple[list[str], list[str]]:
    by = [by] if isinstance(by, str) else list(by)
    metrics = metric_columns(frame) if metrics is None else (
        [metrics] if isinstance(metrics, str) else list(metrics))
    missing = [c for c in [*by, "method", *metrics] if c not in frame.columns]
    if missing:
        raise ValueError(f"the runs table has no column(s) {missing}; "
                         f"columns are {[str(c) for c in frame.columns]}")
    return by, metrics


def done_runs(frame):
    """The rows of finished runs (every row when there is no ``status`` column)."""
    if "status" not in frame.columns:
        return frame
    return frame[frame["status"] == "done"]


def _values(frame, metric) -> np.ndarray:
    """Metric values of the done runs, shape (n,); NaN dropped, infinities kept."""
    column = pd.to_numeric(done_runs(frame)[metric], errors="coerce")
    values = column.to_numpy(dtype=float, na_value=np.nan)
    return values[~np.isnan(values)]


def _groups(frame, by):
    """``(key, rows)`` per group in order of first appearance; NaN keys kept."""
    if not by:
        return [((), frame)]
    return [(key if isinstance(key, tuple) else (key,), rows)
            for key, rows in frame.groupby(by, sort=False, dropna=False)]


def _samples(frame, metric) -> dict[str, np.ndarray]:
    """Values of one metric per method, methods in order of first appearance."""
    return {m: _values(frame[frame["method"] == m], metric)
            for m in pd.unique(frame["method"])}


def quartiles(values) -> tuple[float, float, float]:
    """First quartile, median and third quartile as numpy's linear interpolation.

    Infinite values are ranked beyond every finite one (numpy itself returns NaN when
    it interpolates between two infinities).

    Parameters
    ----------
    values : array-like of shape (n,)
        No NaN.

    Returns
    -------
    (q1, median, q3) : tuple of float
        NaN when ``values`` is empty.
    """
    values = np.asarray(values, float)
    if values.size == 0:
        return (np.nan, np.nan, np.nan)
    finite = values[np.isfinite(values)]
    hi, lo = (finite.max(), finite.min()) if finite.size else (0.0, 0.0)
    stand_in = np.where(values == np.inf, hi + max(1.0, abs(hi)), values)
    stand_in = np.where(values == -np.inf, lo - max(1.0, abs(lo)), stand_in)
    q = np.percentile(stand_in, [25, 50, 75])
    q = np.where(q > hi, np.inf, np.where(q < lo, -np.inf, q))
    if not finite.size:
        q = np.where(np.percentile(stand_in, [25, 50, 75]) == 0.0, np.nan, q)
    return (float(q[0]), float(q[1]), float(q[2]))


def _test(a, b) -> tuple[float, float]:
    """Rank-sum statistic and two-sided p-value; NaN when a sample is empty."""
    if a.size == 0 or b.size == 0:
        return (np.nan, np.nan)
    result = ranksums(a, b)
    return (float(result.statistic), float(result.pvalue))


def _significant(samples, alpha) -> dict[str, bool]:
    """Per method: differs from every other method with runs (rank-sum, p < alpha)."""
    present = [m for m, v in samples.items() if v.size]
    p = {}
    for a, b in itertools.combinations(present, 2):
        p[a, b] = p[b, a] = _test(samples[a], samples[b])[1]
    return {m: len(present) > 1 and m in present
            and all(p[m, o] < alpha for o in present if o != m) for m in samples}


def _metric_stats(samples, alpha) -> dict[str, dict]:
    """:data:`STATS` of one metric per method of one group."""
    stats = {}
    for method, values in samples.items():
        q1, median, q3 = quartiles(values)
        stats[method] = {"median": median, "q1": q1, "q3": q3, "n": int(values.size),
                         "n_diverged": int(np.isinf(values).sum())}
    medians = [s["median"] for s in stats.values() if not np.isnan(s["median"])]
    lowest = min(medians) if len(medians) > 1 else np.nan
    significant = _significant(samples, alpha)
    for method, s in stats.items():
        s["best"] = bool(np.isfinite(lowest) and s["median"] == lowest)
        s["significant"] = significant[method]
    return stats


def summary_table(frame, metrics: list[str] | None = None, by=("problem", "variable"),
                  alpha: float = 0.05) -> pd.DataFrame:
    """Median, quartiles and significance of every metric per group and method.

    Parameters
    ----------
    frame : pandas.DataFrame of shape (n_runs, n_columns)
        One row per run.
    metrics : list of str, optional
        Default: :func:`metric_columns`.
    by : sequence of str, default=("problem", "variable")
        Columns that define a group of comparable runs.
    alpha : float, default=0.05
        Significance level of the two-sided Wilcoxon rank-sum test.

    Returns
    -------
    pandas.DataFrame of shape (n_groups * n_methods, len(by) + 1 + 7 * n_metrics)
        Columns ``*by, method`` then per metric ``{metric}_median``, ``_q1``, ``_q3``,
        ``_n`` (runs used), ``_n_diverged`` (infinite values), ``_best`` (lowest
        median of the group; needs two methods with runs) and ``_significant``
        (differs from every other method of the group with p < alpha).  Groups and
        methods keep their order of first appearance.

    Examples
    --------
    >>> import pandas as pd
    >>> frame = pd.DataFrame({"problem": "robot", "variable": "x", "status": "done",
    ...                       "method": ["a"] * 3 + ["b"] * 3, "seed": [0, 1, 2] * 2,
    ...                       "test_rmse": [1.0, 2.0, 3.0, 10.0, 20.0, float("inf")]})
    >>> table = summary_table(frame)
    >>> table[["method", "test_rmse_median", "test_rmse_n_diverged", "test_rmse_best"]]
      method  test_rmse_median  test_rmse_n_diverged  test_rmse_best
    0      a               2.0                     0            True
    1      b              20.0                     1           False
    """
    by, metrics = check_columns(frame, by, metrics)
    rows = []
    for key, group in _groups(frame, by):
        per_metric = {m: _metric_stats(_samples(group, m), alpha) for m in metrics}
        for method in pd.unique(group["method"]):
            row = {**dict(zip(by, key, strict=True)), "method": method}
            for metric in metrics:
                row.update({f"{metric}_{k}": v for k, v in per_metric[metric][method].items()})
            rows.append(row)
    columns = [*by, "method", *(f"{m}_{s}" for m in metrics for s in STATS)]
    return pd.DataFrame(rows, columns=columns)


def pairwise_tests(frame, metric: str, by=("problem", "variable"),
                   alpha: float = 0.05) -> pd.DataFrame:
    """Two-sided Wilcoxon rank-sum test of every pair of methods in each group.

    Parameters
    ----------
    frame : pandas.DataFrame of shape (n_runs, n_columns)
    metric : str
    by : sequence of str, default=("problem", "variable")
    alpha : float, default=0.05

    Returns
    -------
    pandas.DataFrame of shape (n_pairs, len(by) + 10)
        Columns ``*by, metric, method_a, method_b, n_a, n_b, median_a, median_b,
        statistic`` (positive when ``method_a`` tends to larger values), ``pvalue``,
        ``significant`` (p < alpha) and ``better``: the method with the lower median
        (None when the medians are equal or a method has no runs).
    """
    by, _ = check_columns(frame, by, [metric])
    rows = []
    for key, group in _groups(frame, by):
        samples = _samples(group, metric)
        for a, b in itertools.combinations(samples, 2):
            med_a, med_b = quartiles(samples[a])[1], quartiles(samples[b])[1]
            statistic, p = _test(samples[a], samples[b])
            better = a if med_a < med_b else b if med_b < med_a else None
            rows.append({**dict(zip(by, key, strict=True)), "metric": metric,
                         "method_a": a, "method_b": b, "n_a": samples[a].size,
                         "n_b": samples[b].size, "median_a": med_a, "median_b": med_b,
                         "statistic": statistic, "pvalue": p,
                         "significant": bool(p < alpha), "better": better})
    columns = [*by, "metric", "method_a", "method_b", "n_a", "n_b", "median_a", "median_b",
               "statistic", "pvalue", "significant", "better"]
    return pd.DataFrame(rows, columns=columns)


def status_table(frame) -> pd.DataFrame:
    """Counts of runs per status for every experiment and method.

    Returns
    -------
    pandas.DataFrame of shape (n_experiment_methods, n_keys + n_statuses + 1)
        Columns ``experiment, method`` (those present), ``done``, ``failed``, any other
        status seen, and ``total``.
    """
    keys = [c for c in ("experiment", "method") if c in frame.columns]
    status = frame["status"].astype(object) if "status" in frame.columns else pd.Series(
        "done", index=frame.index, dtype=object)
    names = ["done", "failed", *(s for s in pd.unique(status) if s not in ("done", "failed"))]
    rows = []
    for key, rows_of in _groups(frame.assign(_status=status), keys):
        counts = rows_of["_status"].value_counts(dropna=False)
        row = {**dict(zip(keys, key, strict=True)),
               **{str(s): int(counts.get(s, 0)) for s in names}}
        rows.append({**row, "total": len(rows_of)})
    return pd.DataFrame(rows, columns=[*keys, *map(str, names), "total"])


def _number(x) -> str:
    """3 significant digits; infinity is a diverged run."""
    if np.isnan(x):
        return DASH
    return "diverged" if np.isinf(x) else f"{x:.3g}"


def _cell(row, metric) -> str:
    """``median [q1, q3]``, bold when best, a dagger when significant."""
    n, k = row[f"{metric}_n"], row[f"{metric}_n_diverged"]
    if not n:
        return DASH
    median = _number(row[f"{metric}_median"])
    median = f"**{median}**" if row[f"{metric}_best"] else median
    text = f"{median} [{_number(row[f'{metric}_q1'])}, {_number(row[f'{metric}_q3'])}]"
    text += f" ({k}/{n} diverged)" if k else ""
    return text + (f" {DAGGER}" if row[f"{metric}_significant"] else "")


def _escape(value) -> str:
    return DASH if value is None or value is pd.NA or value != value else (
        str(value).replace("|", "\\|"))


def markdown_table(frame) -> str:
    """A pipe table of ``frame``'s columns and rows (values as text)."""
    lines = ["| " + " | ".join(_escape(c) for c in frame.columns) + " |",
             "|" + "---|" * len(frame.columns)]
    lines += ["| " + " | ".join(_escape(v) for v in row) + " |"
              for row in frame.itertuples(index=False)]
    return "\n".join(lines)


def group_label(by, key) -> str:
    """``"problem = robot, variable = x"`` for the group ``key`` of columns ``by``."""
    return ", ".join(f"{c} = {_escape(v)}" for c, v in zip(by, key, strict=True)) or "all runs"


def _group_table(summary, group, metrics, alpha) -> str:
    used = [m for m in metrics if summary[f"{m}_n"].sum() > 0]
    runs = [int((done_runs(group)["method"] == m).sum()) for m in summary["method"]]
    table = pd.DataFrame({"method": summary["method"].tolist(), "runs": runs,
                          **{m: [_cell(r, m) for _, r in summary.iterrows()] for m in used}})
    notes = (f"Median [first quartile, third quartile] over the done runs, 3 significant "
             f"digits. **Bold**: the lowest median of the group. {DAGGER}: the method differs "
             f"from every other method of the group (two-sided Wilcoxon rank-sum test, "
             f"p < {alpha:g}).")
    if any(summary[f"{m}_n_diverged"].sum() for m in used):
        notes += (" diverged: an infinite error (k/n: k of the n runs used diverged); "
                  "diverged runs rank as the worst.")
    return markdown_table(table) + "\n\n" + notes


def _pairwise_table(group, metrics, alpha) -> str:
    tests = {m: pairwise_tests(group, m, by=(), alpha=alpha) for m in metrics}
    tests = {m: t for m, t in tests.items() if (t["n_a"] * t["n_b"]).sum() > 0}
    if not tests:
        return ""
    first = next(iter(tests.values()))
    table = pd.DataFrame({"pair": [f"{a} vs {b}" for a, b in
                                   zip(first["method_a"], first["method_b"], strict=True)]})
    for metric, t in tests.items():
        table[metric] = [DASH if np.isnan(p) else f"{better} (p = {p:.2g})" if sig and better
                         else f"differ (p = {p:.2g})" if sig else f"n.s. (p = {p:.2g})"
                         for p, sig, better in zip(t["pvalue"], t["significant"], t["better"],
                                                   strict=True)]
    return (f"Pairwise tests: two-sided Wilcoxon rank-sum p-values; when p < {alpha:g} the "
            f"method with the lower median is named, n.s. otherwise.\n\n" + markdown_table(table))


def markdown_report(frame, metrics=None, by=("problem", "variable"), alpha: float = 0.05,
                    title: str | None = None) -> str:
    """The runs as a Markdown document: status, one table per group, pairwise tests.

    Parameters
    ----------
    frame : pandas.DataFrame of shape (n_runs, n_columns)
    metrics, by, alpha
        As in :func:`summary_table`.
    title : str, optional
        Default ``"Experiment report"``.

    Returns
    -------
    str
        A ``## Runs`` section (:func:`status_table`), then per group a ``##`` section
        with methods as rows and metrics as columns (metrics without runs in the group
        left out) and the pairwise tests as a table of method pairs by metrics.
    """
    by, metrics = check_columns(frame, by, metrics)
    parts = [f"# {title or 'Experiment report'}", "## Runs", markdown_table(status_table(frame))]
    for key, group in _groups(frame, by):
        summary = summary_table(group, metrics, by, alpha)
        parts += [f"## {group_label(by, key)}", _group_table(summary, group, metrics, alpha)]
        pairwise = _pairwise_table(group, metrics, alpha)
        parts += [pairwise] if pairwise else []
    return "\n\n".join(parts) + "\n"
