"""One run of the sample-selection study: the iterative algorithm on one problem."""

from __future__ import annotations

import json
import time

import pandas as pd

from symid.sampling import METHODS, IterativeSelection, SelectionHistory, make_method
from symid.studies.sample_selection._data import problem_data
from symid.studies.sample_selection._problems import (
    METHOD_LABELS,
    SelectionProblem,
    get_problem,
    thresholds,
)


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
    changes = {**run.problem.options, **{k: v for k, v in run.method.params.items()
                                         if k != "method"}}
    problem = get_problem(run.problem.model["selection"], **changes)
    record = run_selection(problem, run.method.params["method"], run.seed, n_jobs=1)
    history = SelectionHistory.from_dict(record["history"])
    metrics: dict[str, float | str] = {f"final_rmse:{v}": float(r)
                                       for v, r in history.final_rmse().items()}
    metrics["samples"] = int(history.steps[-1].n_train) if history.steps else problem.n0
    metrics["record"] = json.dumps(record, allow_nan=False)
    return metrics, None
