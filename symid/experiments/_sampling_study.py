"""The sample-selection study of Derner et al. ("Model Learning with Sample Selection").

Building blocks of ``symid reproduce sample-selection``:

- problems (:data:`PROBLEMS`): the simulated mobile robot -- a 500-sample buffer from a
  repetitive task with 20 % random input, a test set of fresh random transitions in the
  operating range, 50 models per iteration -- and the drone -- a buffer of about 1000
  samples of simulated teleoperation, six state variables, 10 models per iteration;
  both start from 5 samples and add 1 per variable and iteration;
- the buffers and test sets of the problems (:func:`problem_data`, built in
  :mod:`symid.experiments._sampling_data`);
- :func:`run_selection`: one (problem, method, seed) -> a JSON-safe record;
- the problem's model learner (:data:`LEARNERS`): SNGP (the seed's, the default) or
  MGGP with settings derived from the SNGP ones (:func:`mggp_settings`); a method's
  ``"learner": "mggp"`` param selects it (:func:`selection_metrics`);
- :func:`selection_curves`, :func:`curves_table`, :func:`plot_selection_curves`: test
  RMSE against the number of training samples per method (median and IQR over runs);
- :func:`samples_needed`: the median number of training samples at which the test
  RMSE first drops below a stated threshold (runs that never get there are counted).
"""

from __future__ import annotations

import dataclasses
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pandas as pd

from symid.experiments._plots import _figure, _save, _slug
from symid.experiments._report import DASH, markdown_table, quartiles
from symid.experiments._sampling_data import problem_data
from symid.learners import learner_class, make_learner
from symid.sampling import METHODS, IterativeSelection, SelectionHistory, make_method

METHOD_LABELS = {"sequential": "Sequential", "random": "Random", "variance": "Max. variance",
                 "coverage": "Output coverage", "permit": "PERMIT",
                 "robust-permit": "Robust PERMIT"}
"""Display names of :data:`symid.sampling.METHODS` in tables and plots."""

STUDY_SR = {"n_features": 4, "max_depth": 5, "population_size": 100, "n_epochs": 4,
            "epoch_length": 250, "n_jobs": 1}
"""SNGP settings of the study (ours; the seed does not give them): small and fast."""

LEARNERS = ("sngp", "mggp")
"""Model learners of the selection runs: ``SNGPRegressor`` (the default) and
``MGGPRegressor`` (:func:`mggp_settings`)."""

SNGP_GENERATIONS_PER_MGGP_GENERATION = 50
"""The MGGP budget of :func:`mggp_settings`: one MGGP generation (``population_size``
individuals) per 50 SNGP generations of the problem's settings."""

_SHARED = ("functions", "constants", "n_restarts", "n_jobs", "time_limit")


def mggp_settings(sngp: dict) -> dict:
    """``MGGPRegressor`` settings comparable to the ``SNGPRegressor`` settings ``sngp``.

    The same function set, constants, restarts, jobs and time limit; as many genes as
    SNGP has features (``max_genes = n_features``), genes as deep as SNGP's features
    (``max_depth``, at most 10); as many individuals as SNGP has nodes
    (``population_size``) and one generation per
    :data:`SNGP_GENERATIONS_PER_MGGP_GENERATION` SNGP generations
    (``n_epochs * epoch_length``).  For :data:`STUDY_SR` that is 4 genes of depth 5,
    100 individuals, 20 generations: about 20 ms a fit on the study's training sets
    of 8-60 samples against SNGP's 17 ms (ours, both problems, median test RMSE no
    worse).  Missing SNGP settings take ``SNGPRegressor``'s defaults.
    """
    from symid.sr import SNGPRegressor

    full = {**SNGPRegressor().get_params(deep=False), **sngp}
    generations = int(full["n_epochs"]) * int(full["epoch_length"])
    out = {k: full[k] for k in _SHARED if k in sngp}
    return {**out, "max_genes": int(full["n_features"]),
            "max_depth": min(int(full["max_depth"]), 10),
            "population_size": max(2, int(full["population_size"])),
            "n_generations": max(1, round(generations / SNGP_GENERATIONS_PER_MGGP_GENERATION))}


@dataclass(frozen=True)
class SelectionProblem:
    """One system of the study and the algorithm's settings on it.

    ``threshold`` of a variable (for :func:`samples_needed`) is ``rel_threshold`` times
    the test RMSE of the persistence model ``x_{k+1} = x_k``.  The buffer and the test
    set come from ``data_seed`` (the same for every run, like the seed's one recorded
    buffer) or, when it is ``None``, from the run's seed.

    ``learner`` (a name of :data:`LEARNERS`) picks the model learner: ``"sngp"``
    (``SNGPRegressor(**regressor)``) or ``"mggp"`` (``MGGPRegressor`` with
    :func:`mggp_settings` of ``regressor``, updated by ``mggp``).
    """

    name: str
    system: str
    n_buffer: int
    n_test: int
    n0: int = 5
    n_s: int = 1
    n_i: int = 15
    n_r: int = 50
    data_seed: int | None = 0
    rel_threshold: float = 0.1
    options: dict = field(default_factory=dict)
    regressor: dict = field(default_factory=lambda: dict(STUDY_SR))
    learner: str = "sngp"
    mggp: dict = field(default_factory=dict)

    def __post_init__(self):
        try:
            learner_class(self.learner, LEARNERS)
        except ValueError as exc:
            raise ValueError(f"sample-selection problem {self.name!r}: {exc}") from None

    def replace(self, **changes) -> SelectionProblem:
        return dataclasses.replace(self, **changes)

    def learner_settings(self) -> dict:
        """The settings of the learner's regressor (without ``random_state``)."""
        if self.learner == "sngp":
            return dict(self.regressor)
        return {**mggp_settings(self.regressor), **self.mggp}

    def make_regressor(self):
        """A new unseeded regressor of the learner (``IterativeSelection`` seeds clones)."""
        return make_learner(self.learner, allowed=LEARNERS, **self.learner_settings())


# ------------------------------------------------------------------ problems
def mobile_robot_problem(**changes) -> SelectionProblem:
    """The simulated mobile robot of the seed (500 samples, 20 % random input, 50 models)."""
    return SelectionProblem("mobile-robot", "mobile-robot", n_buffer=500, n_test=500,
                            n_r=50, options={"random_fraction": 0.2}).replace(**changes)


def drone_problem(**changes) -> SelectionProblem:
    """The drone of the seed (about 1000 teleoperation samples, 6 variables, 10 models)."""
    return SelectionProblem("drone", "drone", n_buffer=1000, n_test=300, n_r=10,
                            n_i=10).replace(**changes)


PROBLEMS = {"mobile-robot": mobile_robot_problem, "drone": drone_problem}


def get_problem(name: str, **changes) -> SelectionProblem:
    """A problem of :data:`PROBLEMS` by name, with settings changed."""
    if name not in PROBLEMS:
        raise ValueError(f"unknown sample-selection problem {name!r}; known: {list(PROBLEMS)}")
    return PROBLEMS[name](**changes)


def thresholds(problem: SelectionProblem, test_X, test_Y) -> dict[str, float]:
    """Per variable, ``rel_threshold`` times the test RMSE of ``x_{k+1} = x_k``."""
    out = {}
    for v in test_Y.columns:
        step = test_Y[v].to_numpy() - test_X[v].to_numpy()
        out[v] = float(problem.rel_threshold * np.sqrt(np.mean(step ** 2)))
    return out


# ------------------------------------------------------------------ one run
def run_selection(problem: SelectionProblem, method: str, seed: int, n_jobs=None,
                  client=None) -> dict:
    """One (problem, method, seed): :class:`~symid.sampling.IterativeSelection` -> a record.

    Parameters
    ----------
    problem : SelectionProblem
    method : str
        A name of :data:`symid.sampling.METHODS`.
    seed : int
        Seeds the SR instances and the random method (and the data when the problem has
        no ``data_seed``).
    n_jobs, client
        Passed to :class:`~symid.sampling.IterativeSelection`.

    Returns
    -------
    dict
        JSON-safe (non-finite numbers are ``None``): ``problem``, ``method``, ``seed``,
        ``settings``, ``thresholds``, ``history`` (:meth:`SelectionHistory.to_dict`:
        per step the iteration, variable, training-set size, test RMSE, chosen and
        refused indices, times), ``equations`` of the final models, ``seconds``.  With
        a learner other than SNGP also ``learner``, and ``settings["regressor"]`` are
        that learner's settings (an SNGP record is unchanged: no ``learner`` key).
    """
    if method not in METHODS:
        raise ValueError(f"unknown selection method {method!r}; known: {list(METHODS)}")
    start = time.perf_counter()
    bX, bY, tX, tY = problem_data(problem, seed)
    sel = IterativeSelection(make_method(method), problem.make_regressor(),
                             n0=problem.n0, n_s=problem.n_s, n_i=problem.n_i, n_r=problem.n_r,
                             n_jobs=n_jobs, client=client, random_state=seed)
    history = sel.fit(bX, bY, tX, tY).history_
    settings = {k: getattr(problem, k) for k in ("n_buffer", "n_test", "n0", "n_s", "n_i",
                                                  "n_r", "data_seed", "rel_threshold")}
    learner = {} if problem.learner == "sngp" else {"learner": problem.learner}
    return {"problem": problem.name, "method": method, **learner, "seed": int(seed),
            "settings": {**settings, "options": dict(problem.options),
                         "regressor": problem.learner_settings()},
            "thresholds": thresholds(problem, tX, tY), "history": history.to_dict(),
            "equations": {v: getattr(m, "equation_", None) for v, m in sel.models_.items()},
            "seconds": time.perf_counter() - start}


def method_key(record) -> str:
    """A record's method in curves and tables: ``permit``, or ``permit+mggp`` when the
    learner is not SNGP (so the two learners' runs are never pooled)."""
    learner = record.get("learner", "sngp")
    return record["method"] if learner == "sngp" else f"{record['method']}+{learner}"


def method_label(key: str) -> str:
    """Display name of a :func:`method_key`: ``PERMIT``, ``PERMIT (MGGP)``."""
    method, _, learner = key.partition("+")
    label = METHOD_LABELS.get(method, method)
    return f"{label} ({learner.upper()})" if learner else label


def _steps(records) -> pd.DataFrame:
    rows = []
    for r in records:
        for s in SelectionHistory.from_dict(r["history"]).steps:
            rows.append({"problem": r["problem"], "method": method_key(r), "seed": r["seed"],
                         "iteration": s.iteration, "variable": s.variable,
                         "n_train": s.n_train, "test_rmse": s.test_rmse})
    return pd.DataFrame(rows, columns=["problem", "method", "seed", "iteration", "variable",
                                       "n_train", "test_rmse"])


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
    fig = _figure(4.2 * cols, 3.2 * rows)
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
    return _save(fig, out_path)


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
    rows = {}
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


def samples_ratio(records, reference: str = "random", variable: str = "all",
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
            path = plot_selection_curves(curves, Path(out_dir) / f"curves-{_slug(problem)}.png",
                                         problem)
            parts.append(f"\n![{problem}]({path.name})")
    return "\n".join(parts) + "\n"


# ------------------------------------------------------------------ the runner's hooks
def selection_metrics(run) -> tuple[dict, None]:
    """``symid reproduce sample-selection``: one run of the experiment runner.

    The run's problem names the study problem (``model["selection"]``) and may change
    its settings (``options``); the method's params give the selection ``method`` and
    may change any other field of :class:`SelectionProblem`: ``n_r``, ``n_i`` (the smoke
    profile does), ``learner`` (``{"method": "permit", "learner": "mggp"}`` learns with
    MGGP), ``mggp`` (MGGP settings).  The metrics are the final test RMSE per variable
    and the whole record as JSON text (``record``).
    """
    import json

    changes = {**run.problem.options, **{k: v for k, v in run.method.params.items()
                                         if k != "method"}}
    problem = get_problem(run.problem.model["selection"], **changes)
    record = run_selection(problem, run.method.params["method"], run.seed, n_jobs=1)
    history = SelectionHistory.from_dict(record["history"])
    metrics = {f"final_rmse:{v}": float(r) for v, r in history.final_rmse().items()}
    metrics["samples"] = int(history.steps[-1].n_train) if history.steps else problem.n0
    metrics["record"] = json.dumps(record, allow_nan=False)
    return metrics, None


def sampling_report(store, experiment, out_dir, plots: bool = True, frame=None) -> list[Path]:
    """Write ``sample-selection.md`` (curves and samples-needed tables) and the curve plots."""
    import json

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


# ------------------------------------------------------------------ the control check
def selected_dataset(method: str = "permit", seed: int = 0, n_samples: int = 24,
                     n_r: int = 20, problem: SelectionProblem | None = None,
                     learner: str | None = None):
    """The ``n_samples`` transitions a selection method picks from the mobile-robot buffer.

    The iterative algorithm adds one sample per state variable and iteration, so it
    starts from ``n0 = n_samples - 3 n_i`` samples with ``n_i = (n_samples - 5) // 3``
    (24 samples: 6 to start, 6 iterations).  The models that guide the selection come
    from ``learner`` (a name of :data:`LEARNERS`; default: the problem's, SNGP).
    Returns a :class:`~symid.data.Dataset` of two-row sequences, like the robot's
    ``uniform`` protocol.
    """
    from symid.systems import make

    problem = problem or mobile_robot_problem()
    if learner is not None:
        problem = problem.replace(learner=learner)
    n_i = (n_samples - problem.n0) // 3
    bX, bY, tX, tY = problem_data(problem, seed)
    sel = IterativeSelection(make_method(method), problem.make_regressor(),
                             n0=n_samples - 3 * n_i, n_s=1, n_i=n_i, n_r=n_r, n_jobs=1,
                             random_state=seed).fit(bX, bY, tX, tY)
    rows = sel.training_indices_
    robot = make("mobile-robot")
    states, inputs = list(robot.state_names), list(robot.input_names)
    runs = [(np.vstack([bX[states].to_numpy()[i], bY[states].to_numpy()[i]]),
             bX[inputs].to_numpy()[i:i + 1]) for i in rows]
    return robot.to_dataset(runs)


def control_check(seeds, method: str = "permit", n_samples: int = 24, n_r: int = 20,
                  learner: str | None = None, regressor=None,
                  problem: SelectionProblem | None = None):
    """Goal reaching with the model learned from ``n_samples`` selected transitions.

    :func:`symid.control.mobile_robot_study` with its data from :func:`selected_dataset`
    (``learner`` guides the selection, ``problem`` gives the buffer, default
    :func:`mobile_robot_problem`; e.g. ``mobile_robot_problem(options={"random_fraction":
    0.2, "noise_std": 0.002})`` selects from measured, noisy poses): per seed, the policy
    computed on the learned model -- fitted by ``regressor``, default the study's SNGP --
    and the one computed on the true model both drive the true robot;
    ``ratio = R_true / R_learned`` (1 at parity).
    """
    from symid.control import mobile_robot_study

    return mobile_robot_study(
        seeds, n_samples=n_samples, regressor=regressor,
        dataset=lambda s: selected_dataset(method, s, n_samples, n_r, problem=problem,
                                           learner=learner))
