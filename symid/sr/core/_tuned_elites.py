"""Elite candidates of a search run, their constants tuned when the run ends.

The SNGP and MGGP populations share one fixed set of constant terminals (0.5, 1, 2), so
a tuned constant cannot go back into the population.  Instead a run keeps an archive of
elites -- the model a restart ends with, before its population is replaced, and the
run's best -- and when the search ends, each elite is refitted (:func:`finalize`), its
constants are tuned (:func:`symid.sr.core._constants.tune_constants`), and the best tuned
model (quantised training RMSE, then complexity) is the run's result.  The run's best
model is tuned with each of its features alone and with its 2- and 3-feature
backward-stepwise submodels too: a single tuned feature can be an exact model that the
joint tuning of ten features, most of them junk, does not reach.  A structure that
lost to the best one with the set's constants can win once its constants are tuned
(``x*y/(1 + 0.37*x**2)`` found as ``x*y/(1 + 0.5*x**2)`` in a restart that stalled).
"""

from __future__ import annotations

import time
from typing import Any

import numpy as np

from symid.expr import compile_trees
from symid.sr.core._constants import stable_lstsq, tune_constants

MAX_ELITES = 2
"""Most restart elites tuned at the end of a run (the best by untuned RMSE)."""
RUN_EVALUATIONS = 40
"""Model evaluations the tuning of one candidate may take at the end of a run."""
SUBMODEL_SIZES = (1, 2, 3)
"""Sizes of the final model's submodels tuned as candidates too (size 1: every feature
alone; sizes 2 and 3: the backward-stepwise ones)."""


class EliteArchive:
    """The elites a run offers, as ``(key, trees, columns)`` (columns may be None)."""

    def __init__(self, enabled: bool, size: int = MAX_ELITES):
        self.enabled, self.size = enabled, size
        self.items: list[tuple[tuple, list, np.ndarray | None]] = []

    def offer(self, key, make) -> None:
        """Keep the elite ``make()`` returns (``(trees, columns)``) under ``key``; the
        call is made only when the archive is on."""
        if not self.enabled:
            return
        trees, columns = make()
        if any(list(t) == list(trees) for _, t, _ in self.items):
            return
        self.items.append((tuple(key), list(trees), columns))
        self.items.sort(key=lambda item: item[0])
        del self.items[self.size:]


def tune_elites(final, archive: EliteArchive, X, y, variables, quantum, fixed, finalize,
                time_left=None, max_depth=None) -> tuple[tuple, dict]:
    """The best of the run's final model, its small submodels and its elites, all tuned,
    and what tuning did.

    Parameters
    ----------
    final : tuple
        ``(trees, coef, b0, rmse)`` of the run's finalized best model.
    archive : EliteArchive
    X, y : ndarray
        The run's rows.
    variables : sequence of str
    quantum : float
        The run's RMSE quantum (ties below it go to the simpler model).
    fixed : set of Expr
        Prior-feature trees ``finalize`` keeps.
    finalize : callable
        :func:`symid.sr.core._final.finalize`.
    time_left : callable or None
        Seconds left in the run's budget for tuning; a candidate is tuned only while
        some are left.
    max_depth : int or None
        The search's deepest tree (inserted argument scales keep within it).

    Returns
    -------
    (trees, coef, b0, rmse), dict
        The chosen model, and ``{"n_tuned", "n_improved", "seconds", "rmse_before",
        "rmse_after", "from_elite", "won_by"}``; ``won_by`` is ``"final"`` (the run's best
        model, tuned or not), ``"submodel"`` (one of its small submodels) or ``"elite"``
        (another restart's model).
    """
    start = time.perf_counter()
    info: dict[str, Any] = {"n_tuned": 0, "n_improved": 0, "seconds": 0.0,
                            "rmse_before": float(final[3]), "rmse_after": float(final[3]),
                            "from_elite": False, "won_by": "final"}
    if not archive.enabled or final[3] < quantum:
        return final, info
    best, best_key = final, _key(final, quantum)
    for kind, candidate in _candidates(final, archive, X, y, variables, quantum, fixed,
                                       finalize):
        if time_left is not None and time_left() <= 0:
            break
        trees, coef, b0, rmse = candidate
        out = tune_constants(trees, X, y, variables, max_depth=max_depth,
                             max_evaluations=RUN_EVALUATIONS)
        info["n_tuned"] += 1
        if out.accepted:
            info["n_improved"] += 1
            candidate = _refinalize(out, X, y, variables, quantum, fixed, finalize)
        key = _key(candidate, quantum)
        if key < best_key:
            best, best_key = candidate, key
            info["from_elite"], info["won_by"] = kind == "elite", kind
    info["rmse_after"] = float(best[3])
    info["seconds"] = time.perf_counter() - start
    return best, info


def _candidates(final, archive, X, y, variables, quantum, fixed, finalize):
    """The final model, its small backward-stepwise submodels, then each archived elite,
    finalized on the run's rows."""
    yield "final", final
    yield from (("submodel", m) for m in _submodels(final, X, y, variables, fixed))
    for _, trees, columns in archive.items:
        if columns is None:
            columns = (compile_trees(trees, variables).evaluate(X).T if trees
                       else np.empty((len(y), 0)))
        if not np.all(np.isfinite(columns)):
            continue
        candidate = finalize(trees, columns, y, quantum, fixed)
        if list(candidate[0]) != list(final[0]):
            yield "elite", candidate


def _refinalize(out, X, y, variables, quantum, fixed, finalize):
    """A tuned model through ``finalize`` again: tuned features may make others redundant."""
    trees = list(out.features)
    columns = compile_trees(trees, variables).evaluate(X).T
    again = finalize(trees, columns, y, quantum, fixed)
    if np.floor(again[3] / quantum) <= np.floor(out.rmse / quantum) and np.isfinite(again[3]):
        return again
    return (trees, out.coefficients, out.intercept, out.rmse)


def _submodels(final, X, y, variables, fixed, sizes=SUBMODEL_SIZES):
    """Every single feature of ``final``, and its backward-stepwise submodels with the
    other ``sizes`` of evolved features (each step drops the feature whose removal raises
    the least-squares RMSE least): on clean data one tuned feature can be the whole
    model, which the joint tuning of ten features, most of them junk, misses."""
    trees = list(final[0])
    if len(trees) <= min(sizes):
        return
    F = compile_trees(trees, variables).evaluate(X).T
    held = [j for j, t in enumerate(trees) if t in fixed]
    keep = [j for j in range(len(trees)) if j not in held]
    found = [sorted(held + [j]) for j in keep] if 1 in sizes else []
    while len(keep) > 1:
        costs = [stable_lstsq(F[:, held + [k for k in keep if k != j]], y)[2] for j in keep]
        keep = [k for i, k in enumerate(keep) if i != int(np.argmin(costs))]
        if len(keep) in sizes and len(keep) > 1:
            found.append(sorted(held + keep))
    for idx in found:
        coef, b0, rmse, _ = stable_lstsq(F[:, idx], y)
        yield [trees[j] for j in idx], coef, b0, rmse


def _key(model, quantum) -> tuple:
    trees, _, _, rmse = model
    return (np.floor(rmse / quantum), sum(t.size for t in trees))
