"""The accuracy--complexity front of an SR fit, and the rule that picks its model.

Design (*ours*; the papers fix ``n_features`` and keep every feature the search
evolved).  On noisy data a search with ``n_features`` features fits the noise with the
ones it does not need, and no criterion on the training rows removes them afterwards,
because the search shaped them on those very rows.  So, with ``validation_fraction``
(default 0.25) of the rows held out, drawn with the estimator's seed:

1. the search runs on the other rows (the *fit rows*), with ``n_features`` as the most
   features it may use;
2. candidate feature subsets of its model are enumerated along the backward and the
   forward stepwise paths (each step removes, or adds, the feature whose removal
   raises, or whose addition lowers, the fit-row residual least, or most), plus the
   intercept alone; prior features are in every subset;
3. each subset's coefficients are fitted by least squares on the fit rows (centred,
   equilibrated columns, an SVD), and it is scored by its RMSE on the held-out rows.
   A subset is *ill-posed*, and takes no part, when its standardised design has a
   condition number above ``COND_MAX`` or a term's contribution over the fit rows
   spans more than ``CANCEL_RATIO`` times the target's range (terms that cancel);
4. the subsets not dominated in (complexity in nodes, held-out RMSE) are the front;
5. ``model_`` is the smallest model of the front whose held-out error is within the
   noise of the best one's: the mean paired difference of their squared held-out
   residuals is at most ``BAND_Z`` of its standard error (the one-standard-error
   rule on paired residuals), and its held-out RMSE at most ``1 + BAND_REL`` times
   the best (the standard error of a few held-out rows is itself noisy).  On clean
   data the best error is near zero and only an exact model is within the band: the
   smallest exact model is chosen;
6. every model of the front is refitted on all the rows (features kept).

On small data (at most ``LADDER_ROWS`` fit rows) a search with many features shapes the
spare ones on the few rows it has, and its features are approximations of the true
terms (``sin(x3)*cos(x2)`` for ``x3*cos(x2)`` on 18 noisy rows of the mobile robot); a
search with fewer features cannot afford that.  So there, unless the first search fits
the fit rows exactly, the engine also searches at each size of ``LADDER`` below
``n_features``, and the features of every search join the candidates (each search's
subsets along its own paths, and the forward path over all of them).  The searches
share the fit's ``time_limit`` evenly.

With ``tune_constants`` the constants inside the features of every model of the front
are tuned on the fit rows (variable projection, :mod:`symid.sr.core._constants`, at most
``TUNE_EVALUATIONS`` evaluations each); a tuned model takes its subset's place when its
held-out RMSE is lower, and the front is taken again.  This is where tuning pays on
noisy data (``exp(-c*t)`` found in 3 of 3 noisy fits instead of 1).

Pruning needs no step of its own: the backward path is the pruning of the search's
model, judged on the held-out rows.  Fewer than ``MIN_ROWS`` rows (or
``validation_fraction=0``) keep the papers' rule: the search sees every row and the
model is its whole model; the front is then scored on training error, for
information only.
Work on the front is bounded at any data size: subsets are fitted and scored on at
most ``SCORE_ROWS`` rows each, drawn with the seed (an RMSE on 5000 rows is measured to
about 1 %).
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from symid._utils._random import check_random_state
from symid.expr import feature_safe
from symid.sr.core._constants import tune_constants  # which imports the search
from symid.sr.core._final import snap_coefficients
from symid.sr.core._rounding import round_constants
from symid.sr.core._working_set import REFIT_SECONDS_PER_CELL, evaluate_blocks, refine

VALIDATION_FRACTION = 0.25
MIN_ROWS = 8
SCORE_ROWS = 5_000
BAND_Z = 1.0
BAND_REL = 0.1
EXACT_REL = 1e-9
COND_MAX = 1e8
CANCEL_RATIO = 100.0
TIE_REL = 1e-9
TUNE_EVALUATIONS = 40
LADDER = (1, 2, 3, 5)
LADDER_ROWS = 1000


@dataclass(frozen=True)
class FrontEntry:
    """One model of the front: a subset of the searched features.

    ``coefficients``/``intercept``/``train_rmse`` are those of the refit on all rows;
    ``val_rmse`` is the held-out RMSE of the fit on the fit rows (NaN without a
    held-out split).
    """

    features: tuple
    coefficients: np.ndarray
    intercept: float
    train_rmse: float
    val_rmse: float
    complexity: int


def config_terms(config) -> int:
    """The most terms a run's model has (features or genes, prior ones included)."""
    return int(getattr(config, "n_features", 0) or getattr(config, "max_genes", 0)
               + config.space.n_fixed)


def front_seconds(n_samples: int, config, n_searches: int = 1) -> float:
    """Seconds a fit keeps for its front (*ours*; ``benchmarks/limits.py`` checks it): the
    candidates of ``n_searches`` searches evaluated and refitted on all the rows, and
    their subsets fitted on at most ``SCORE_ROWS`` rows, at ``REFIT_SECONDS_PER_CELL`` a
    row and column (each search keeps its own time for the nodes it forward-selects)."""

    terms = config_terms(config) + 1
    rows = min(n_samples, SCORE_ROWS)
    return REFIT_SECONDS_PER_CELL * terms * (1.5 * n_samples + 20 * n_searches * rows)


def ladder_sizes(n_terms: int, n_fit: int) -> tuple[int, ...]:
    """The smaller sizes searched besides ``n_terms`` on small data (see the module)."""
    if n_fit > LADDER_ROWS:
        return ()
    return tuple(k for k in LADDER if k < n_terms)


def front_row(index, n: int) -> int:
    """``index`` of a front of ``n`` rows as a row number in ``[0, n)`` (negative counts
    from the end); a TypeError or IndexError naming it otherwise."""
    if isinstance(index, bool) or not isinstance(index, int | np.integer):
        raise TypeError(f"select: index must be an int, got {type(index).__name__}")
    if not -n <= index < n:
        raise IndexError(f"select: index {index} out of range: the front has {n} model(s)")
    return int(index) % n


def check_fraction(value):
    """Parameter check of ``validation_fraction``: a number in ``[0, 0.5]``."""
    if (isinstance(value, (int, float, np.floating, np.integer)) and not isinstance(value, bool)
            and 0.0 <= float(value) <= 0.5):
        return None
    return "must be a number in [0, 0.5] (0: no held-out rows, the papers' rule)"


def split_rows(n_samples: int, fraction: float, random_state):
    """``(fit rows, held-out rows)`` sorted, or None when no rows are held out."""
    if fraction <= 0 or n_samples < MIN_ROWS:
        return None
    n_out = max(2, int(round(fraction * n_samples)))
    order = check_random_state(random_state).permutation(n_samples)
    return np.sort(order[n_out:]), np.sort(order[:n_out])


def _fit(columns, y):
    """Least squares with intercept on centred, equilibrated columns (SVD): ``(coef,
    b0, residual, condition number of the standardised design)``."""
    if columns.shape[1] == 0:
        b0 = float(np.mean(y))
        return np.zeros(0), b0, y - b0, 1.0
    means = columns.mean(axis=0)
    centred = columns - means
    scale = np.sqrt(np.mean(centred**2, axis=0))
    scale[~(scale > 0)] = 1.0
    u, s, vt = np.linalg.svd(centred / scale, full_matrices=False)
    keep = s > s[0] * 1e-13 if s.size and s[0] > 0 else np.zeros(s.shape, bool)
    coef = (vt[keep].T @ ((u[:, keep].T @ (y - y.mean())) / s[keep])) / scale
    b0 = float(y.mean() - means @ coef)
    cond = float(s[0] / s[-1]) if s.size and s[-1] > 0 else np.inf
    return coef, b0, y - b0 - columns @ coef, cond


class _Gram:
    """Residual sums of squares of column subsets from the standardised Gram matrix
    (fast enough for the stepwise paths; the subsets are then scored by an SVD fit)."""

    def __init__(self, columns, y):
        with np.errstate(over="ignore", invalid="ignore"):
            centred = columns - columns.mean(axis=0)
            scale = np.sqrt(np.mean(centred**2, axis=0))
            scale[~(scale > 0)] = 1.0
            z = centred / scale
            yc = y - y.mean()
            self.G, self.c, self.total = z.T @ z, z.T @ yc, float(yc @ yc)

    def rss(self, subset) -> float:
        if not subset:
            return self.total
        idx = np.asarray(subset)
        G, c = self.G[np.ix_(idx, idx)], self.c[idx]
        if not (np.all(np.isfinite(G)) and np.all(np.isfinite(c))):
            return np.inf          # a column too large to standardise (its square overflows)
        try:
            coef = np.linalg.lstsq(G, c, rcond=1e-12)[0]
        except np.linalg.LinAlgError:
            return np.inf
        return self.total - float(c @ coef)


def stepwise_subsets(columns, y, fixed, backward: bool = True) -> list[tuple[int, ...]]:
    """Subsets of the columns along the backward (unless not ``backward``) and forward
    stepwise paths (by residual on ``columns, y``), each containing the ``fixed`` columns."""
    k = columns.shape[1]
    gram = _Gram(columns, y)
    free = [j for j in range(k) if j not in fixed]
    subsets = {tuple(range(k)), tuple(sorted(fixed))}
    current = list(range(k))
    while backward and any(j in current for j in free):
        drop = min((j for j in current if j not in fixed),
                   key=lambda j: gram.rss([i for i in current if i != j]))
        current.remove(drop)
        subsets.add(tuple(current))
    current, left = sorted(fixed), list(free)
    while left:
        add = min(left, key=lambda j: gram.rss(sorted(current + [j])))
        left.remove(add)
        current = sorted(current + [add])
        subsets.add(tuple(current))
    return sorted(subsets, key=lambda s: (len(s), s))


def ill_posed(columns, coef, cond: float, y_range: float) -> bool:
    """Whether a fit's design is ill-conditioned or its terms cancel (see the module)."""
    if not np.isfinite(cond) or cond > COND_MAX:
        return True
    if columns.shape[1] == 0:
        return False
    spans = np.ptp(columns, axis=0) * np.abs(coef)
    return bool(np.any(spans > CANCEL_RATIO * max(y_range, 1e-300)))


@dataclass(frozen=True)
class _Scored:
    subset: tuple
    coef: np.ndarray
    b0: float
    residual: np.ndarray    # held-out rows (training rows without a split)
    complexity: int
    tuned: tuple | None = None   # the subset's features with tuned constants

    @property
    def rmse(self) -> float:
        return float(np.sqrt(np.mean(self.residual**2)))


def group_subsets(groups, fit_cols, y_fit, fixed, max_terms: int) -> list[tuple[int, ...]]:
    """The stepwise subsets of every group of columns (a search's features), and the
    forward path over all of them, of at most ``max_terms`` columns."""
    subsets: set[tuple[int, ...]] = set()
    for group in groups:
        g = sorted(set(group) | fixed)
        local = {i for i, j in enumerate(g) if j in fixed}
        subsets.update(tuple(g[i] for i in s)
                       for s in stepwise_subsets(fit_cols[:, g], y_fit, local))
    if len(groups) > 1:
        subsets.update(stepwise_subsets(fit_cols, y_fit, fixed, backward=False))
    return sorted((s for s in subsets if len(s) <= max(max_terms, len(fixed))),
                  key=lambda s: (len(s), s))


def score_subsets(trees, subsets, fit_cols, y_fit, val_cols, y_val) -> list[_Scored]:
    """Every well-posed subset, fitted on the fit rows, scored on the others."""
    y_range = float(np.ptp(y_fit))
    out = []
    for subset in subsets:
        cols = fit_cols[:, list(subset)]
        coef, b0, _, cond = _fit(cols, y_fit)
        if subset and ill_posed(cols, coef, cond, y_range):
            continue
        residual = y_val - b0 - val_cols[:, list(subset)] @ coef
        if np.all(np.isfinite(residual)):
            out.append(_Scored(subset, coef, b0, residual,
                               int(sum(trees[j].size for j in subset))))
    return out


def nondominated(scored: list[_Scored]) -> list[_Scored]:
    """The scored subsets no other beats in both complexity and RMSE, by complexity
    (RMSEs within ``TIE_REL`` of each other count as equal)."""
    ranked = sorted(scored, key=lambda s: (s.complexity, s.rmse, len(s.subset)))
    front, best = [], np.inf
    for s in ranked:
        if s.rmse < best * (1.0 - TIE_REL):
            front.append(s)
            best = s.rmse
    return front


def representatives(trees, columns, fixed) -> np.ndarray:
    """For each feature, the index of the one that stands for it (itself, or a feature
    whose column is proportional to its own up to an offset: the prior feature, else the
    smaller tree); -1 for a constant or non-finite column."""
    with np.errstate(all="ignore"):
        z = columns - columns.mean(axis=0)
        norms = np.sqrt(np.sum(z**2, axis=0))
        z = z / np.where(norms > 0, norms, 1.0)
        corr = np.abs(z.T @ z)
    rep = np.full(len(trees), -1)
    kept: list[int] = []
    for j in sorted(range(len(trees)), key=lambda j: (j not in fixed, trees[j].size, j)):
        if j in fixed:
            rep[j] = j
            kept.append(j)
        elif np.isfinite(norms[j]) and norms[j] > 0:
            same = [i for i in kept if corr[j, i] > 1.0 - 1e-12]
            rep[j] = same[0] if same else j
            if not same:
                kept.append(j)
    return rep


def choose(front: list[_Scored], y_scale: float) -> int:
    """Index of the smallest model within the noise band of the best (see the module)."""
    rmse = np.array([s.rmse for s in front])
    b = int(np.argmin(rmse))
    floor = EXACT_REL * y_scale
    best_sq = front[b].residual ** 2
    m = best_sq.shape[0]
    for i, s in enumerate(front):
        if rmse[i] > (1.0 + BAND_REL) * rmse[b] + floor:
            continue
        d = s.residual**2 - best_sq
        se = float(np.std(d, ddof=1) / np.sqrt(m)) if m > 1 else 0.0
        if float(np.mean(d)) <= BAND_Z * se + floor**2:
            return i
    return b


def _cap(rows: np.ndarray, rng) -> np.ndarray:
    if rows.shape[0] <= SCORE_ROWS:
        return rows
    return np.sort(rng.choice(rows, size=SCORE_ROWS, replace=False))


def build_front(groups, X, y, variables, split, fixed_trees, quantum, random_state,
                max_terms: int, tune: bool = False, box=None, max_depth: int | None = None,
                deadline=None, rounded: bool = False, checked=frozenset()):
    """The front of one or more searched models and the index of the chosen entry.

    Parameters
    ----------
    groups : sequence of sequence of Expr
        The candidate features of each search (its model's, prior ones among them, and
        its population's forward-selected nodes).
    X, y : ndarray
        All the training rows.
    variables : list of str
    split : tuple of ndarray or None
        ``(fit rows, held-out rows)`` from :func:`split_rows`; None: no held-out rows.
    fixed_trees : set of Expr
        Prior features: in every subset.
    quantum : float
        The objective's quantum on all rows (for rounding coefficients to +-1).
    random_state : int, Generator or None
        Seed of the row caps.
    max_terms : int
        Most terms of a model (``n_features`` or ``max_genes``, prior features included).
    tune : bool, default=False
        Tune the constants inside the features of the front's models on the fit rows
        (:func:`symid.sr.tune_constants`); a tuned model replaces its subset when its
        held-out RMSE is lower.
    box : tuple of ndarray or None
        ``(lower, upper)``: every evolved feature must be safe there
        (:func:`symid.expr.feature_safe`; tuned constants too); None: no check.
    max_depth : int or None
        Deepest feature the tuning may make (it may insert a scale inside a function).
    deadline : Deadline or None
        The fit's deadline: a model is tuned only while the time left exceeds what the
        last tuning took (the rest keep their constants), so ``time_limit`` holds.
    rounded : bool, default=False
        Round every model's constants to the fewest digits the rows support
        (:func:`symid.sr.core._rounding.round_constants`), after the choice.
    checked : set of Expr
        Features whose safety their maker checked (:mod:`symid.sr.core._transforms`):
        they pass the safety test of ``box``.

    Returns
    -------
    (list of FrontEntry, int or None)
        The front by complexity and the chosen entry (None without held-out rows: the
        caller keeps the searched model, the papers' result).
    """
    safe = _safety(variables, box, set(fixed_trees) | set(checked))
    groups = [tuple(t for t in g if safe(t)) for g in groups]
    trees = list(dict.fromkeys(t for g in groups for t in g))
    columns = evaluate_blocks(trees, variables, X)
    rng = check_random_state(random_state)
    rows = (np.arange(len(y)), np.arange(len(y))) if split is None else split
    fit, val = (_cap(r, rng) for r in rows)
    rep = representatives(trees, columns[fit], {j for j, t in enumerate(trees)
                                                if t in fixed_trees})
    union = sorted({int(r) for r in rep if r >= 0})
    where = {j: i for i, j in enumerate(union)}
    index = {t: where[int(rep[j])] for j, t in enumerate(trees) if rep[j] >= 0}
    trees, columns = [trees[j] for j in union], np.asarray(columns[:, union])
    fixed = {i for i, t in enumerate(trees) if t in fixed_trees}
    local = [sorted({index[t] for t in g if t in index}) for g in groups]
    subsets = group_subsets(local, columns[fit], y[fit], fixed, max_terms)
    scored = score_subsets(trees, subsets, columns[fit], y[fit], columns[val], y[val])
    front = nondominated(scored) or [_intercept_only(y[fit], y[val])]
    if tune and split is not None:
        front = nondominated(_tuned_front(front, fixed, deadline, lambda s: _tuned(
            s, trees, X, y, variables, (fit, val), safe, max_depth)))
    chosen = None if split is None else choose(front, max(float(np.std(y)), 1e-300))
    return [_entry(s, trees, columns, y, quantum, split is not None, X, variables,
                   safe if rounded else None) for s in front], chosen


def _tuned_front(front, fixed, deadline, tune) -> list:
    """Every model of ``front`` tuned (prior features stay as given) while the deadline
    leaves at least the time of the last tuning."""
    out, last = [], 0.0
    for s in front:
        if fixed & set(s.subset) or (deadline is not None and deadline.expired(last)):
            out.append(s)
            continue
        start = time.perf_counter()
        out.append(tune(s))
        last = time.perf_counter() - start
    return out


def _safety(variables, box, fixed_trees):
    """A test ``tree -> bool``: safe on ``box`` (prior features always pass)."""
    if box is None:
        return lambda tree: True
    lower, upper = box
    return lambda tree: tree in fixed_trees or feature_safe(tree, variables, lower, upper)


def _tuned(s: _Scored, trees, X, y, variables, rows, safe, max_depth) -> _Scored:
    """``s`` with the constants inside its features tuned on the fit rows, when that
    keeps them safe and lowers its held-out RMSE (else ``s``)."""
    features = tuple(trees[j] for j in s.subset)
    if not features:
        return s
    fit, val = rows
    t = tune_constants(features, X[fit], y[fit], variables, max_evaluations=TUNE_EVALUATIONS,
                       max_depth=max_depth)
    if not t.accepted or not all(safe(f) for f in t.features):
        return s
    with np.errstate(all="ignore"):
        cols = evaluate_blocks(t.features, variables, X[val])
        residual = y[val] - t.intercept - cols @ t.coefficients
    if not (np.all(np.isfinite(residual))
            and np.sqrt(np.mean(residual**2)) < s.rmse * (1.0 - TIE_REL)):
        return s
    return _Scored(s.subset, np.asarray(t.coefficients, float), float(t.intercept), residual,
                   int(sum(f.size for f in t.features)), tuple(t.features))


def _entry(s, trees, columns, y, quantum, held_out: bool, X=None, variables=None,
           rounding=None) -> FrontEntry:
    """A scored subset refitted on all rows; with ``rounding`` (the features' safety
    test) its constants are rounded where the rows allow it."""
    features = s.tuned or tuple(trees[j] for j in s.subset)
    cols = (evaluate_blocks(features, variables, X) if s.tuned
            else columns[:, list(s.subset)])
    coef, b0, rmse = refine(cols, y, s.coef, s.b0)
    coef, b0, rmse = snap_coefficients(cols, y, coef, b0, rmse, quantum)
    complexity = s.complexity
    if rounding is not None:
        found, coef, b0, rmse = round_constants(features, cols, y, coef, b0, quantum,
                                                variables, X, rounding)
        features = tuple(found)
        complexity = int(sum(f.size for f in features))
    return FrontEntry(features, coef, b0, rmse, s.rmse if held_out else np.nan, complexity)


def _intercept_only(y_fit, y_val):
    b0 = float(np.mean(y_fit))
    return _Scored((), np.zeros(0), b0, y_val - b0, 0)
