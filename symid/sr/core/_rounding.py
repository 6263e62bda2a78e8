"""A fitted model's constants rounded to the fewest digits its data support.

Where a model's constants estimate round physical constants (``0.05``, ``1``, ``20``),
a fit on noisy rows returns them as ``0.0501``, ``0.99949`` and an intercept of
``0.0015``.  :func:`round_constants` replaces each by its shortest decimal rounding that
the data do not reject, and refits the rest:

* the parameters are the intercept, the linear coefficients and the constants inside
  the features (those that tuning or the search made, not the round ones of the
  terminal set, which have nothing to round);
* a parameter's candidates are 0 and its roundings to 1, 2, ..., ``DIGITS``
  significant digits, roundest first (a coefficient rounded to 0 drops its term);
* a candidate is kept when fixing the parameter there and refitting the free linear
  parameters by least squares does not raise the Bayesian information criterion
  ``n log(RSS / n) + k log n``: the model has one free parameter fewer, so the residual
  sum of squares may grow by at most the factor ``n^(1/n)`` (on 300 rows 1.9 %: a
  coefficient within about 2.4 standard errors of the rounded value);
* residual sums below the fit's quantum (``n * quantum**2``) count as equal, so an
  exact fit keeps its exact constants and ``2.0000000003`` becomes ``2``.

The parameters are taken one at a time, in a fixed order (intercept, coefficients,
inner constants), each against the model as the previous ones left it; every step
lowers or keeps the criterion.  Written here: the regression libraries symid uses
round nothing, and SymPy's ``nsimplify`` guesses closed forms without asking the data.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from symid.expr import Call, Const, Expr
from symid.sr.core._working_set import evaluate_blocks

DIGITS = 3
"""Most significant digits of a rounded constant."""
ROUND_ROWS = 50_000
"""Most rows (evenly strided) the candidates are judged on."""
MIN_ROWS = 8
"""Fewer rows than this: nothing is rounded (the criterion needs a sample)."""


def roundings(value: float, zero: bool = False) -> list[float]:
    """The roundings of ``value`` to 1..``DIGITS`` significant digits that differ from it,
    roundest first (0 first with ``zero``).

    >>> roundings(0.0501), roundings(2.0), roundings(0.00147, zero=True)
    ([0.05], [], [0.0, 0.001, 0.0015])
    """
    out = [0.0] if zero and value != 0.0 else []
    if not np.isfinite(value) or value == 0.0:
        return out
    for d in range(1, DIGITS + 1):
        r = float(f"{value:.{d - 1}e}")
        if r != value and r not in out:
            out.append(r)
    return out


def _constant_paths(tree: Expr, path=()) -> list[tuple[tuple[int, ...], float]]:
    """``(path, value)`` of every constant of ``tree`` (a path is the operand indices)."""
    if isinstance(tree, Const):
        return [(path, float(tree.value))]
    if isinstance(tree, Call):
        return [p for i, a in enumerate(tree.args) for p in _constant_paths(a, path + (i,))]
    return []


def _with_constant(tree: Expr, path: tuple[int, ...], value: float) -> Expr:
    if not path:
        return Const(value)
    assert isinstance(tree, Call)
    if value == 1.0 and len(path) == 1 and tree.function == "*":
        return tree.args[1 - path[0]]           # 1*a is a
    args = list(tree.args)
    args[path[0]] = _with_constant(args[path[0]], path[1:], value)
    return Call(tree.function, tuple(args))


class _Fit:
    """Least squares of ``y`` on the free columns, with fixed coefficients (and
    intercept) subtracted first."""

    def __init__(self, columns: np.ndarray, y: np.ndarray, quantum: float):
        self.columns, self.y = columns, y
        self.n = y.shape[0]
        self.floor = max(self.n * quantum**2, np.finfo(float).tiny)

    def solve(self, fixed: dict):
        """``(coef, b0, rss)`` with ``fixed`` mapping a column index or ``"b0"`` to its
        value; the others are least squares."""
        k = self.columns.shape[1]
        free = [j for j in range(k) if j not in fixed]
        target = self.y - sum((v * self.columns[:, j] for j, v in fixed.items()
                               if j != "b0"), np.zeros(self.n))
        if "b0" in fixed:
            target = target - fixed["b0"]
        design = self.columns[:, free]
        if "b0" not in fixed:
            design = np.column_stack([design, np.ones(self.n)])
        coef = np.zeros(k)
        b0 = float(fixed.get("b0", 0.0))
        if design.shape[1]:
            scale = np.sqrt(np.mean(design**2, axis=0))
            scale[~(scale > 0)] = 1.0
            sol = np.linalg.lstsq(design / scale, target, rcond=None)[0] / scale
            coef[free] = sol[:len(free)]
            if "b0" not in fixed:
                b0 = float(sol[-1])
        for j, v in fixed.items():
            if j != "b0":
                coef[j] = v
        residual = target - design @ sol if design.shape[1] else target
        return coef, b0, float(residual @ residual)

    def with_column(self, j: int, column: np.ndarray) -> _Fit:
        """The same fit (and floor) with column ``j`` replaced."""
        out = _Fit.__new__(_Fit)
        out.columns, out.y, out.n, out.floor = self.columns.copy(), self.y, self.n, self.floor
        out.columns[:, j] = column
        return out

    def worse(self, rss: float, reference: float) -> bool:
        """Whether one free parameter fewer at ``rss`` raises the criterion over
        ``reference``."""
        a, b = max(rss, self.floor), max(reference, self.floor)
        return not (np.isfinite(a) and self.n * np.log(a / b) <= np.log(self.n))


def round_constants(features, columns, y, coef, b0, quantum: float, variables=None, X=None,
                    safe: Callable[[Expr], bool] | None = None):
    """``(features, coef, b0, rmse)`` with the model's constants rounded where the data
    allow it (see the module).

    Parameters
    ----------
    features : sequence of Expr
        The model's features.
    columns : ndarray of shape (n_samples, n_features)
        Their values on the rows of ``y``.
    y : ndarray of shape (n_samples,)
    coef, b0 : ndarray, float
        The least-squares fit on those rows.
    quantum : float
        RMSE differences below this are ties (the fit's quantum).
    variables, X : list of str and ndarray, optional
        The variables and rows of ``columns``; without them the constants inside the
        features are left alone.
    safe : callable, optional
        A feature with a rounded inner constant is kept only if ``safe(feature)``.

    Returns
    -------
    tuple
        The features (inner constants rounded; those whose coefficient became 0
        left out), coefficients, intercept and RMSE on the rows of ``y``.
    """
    original = features = list(features)
    y = np.asarray(y, dtype=float)
    n = y.shape[0]
    rmse = float(np.sqrt(np.mean((y - b0 - columns @ coef) ** 2)))
    if n < MIN_ROWS:
        return features, coef, b0, rmse
    step = -(-n // ROUND_ROWS)
    fit = _Fit(np.asarray(columns)[::step], y[::step], quantum)
    fixed: dict = {}
    rss = _round_linear(fit, fixed, len(features))
    changed = False
    if X is not None and variables is not None:
        rounded, fit, rss = _round_inner(features, fit, fixed, rss, variables,
                                         np.asarray(X)[::step], safe)
        changed = rounded != features
        features = rounded
        if changed:
            rss = _round_linear(fit, fixed, len(features))
    with np.errstate(all="ignore"):
        full = evaluate_blocks(features, variables, X) if changed else np.asarray(columns)
        coef_r, b0_r, rss_r = _Fit(full, y, quantum).solve(fixed)
    new_rmse = float(np.sqrt(rss_r / n))
    if not np.isfinite(new_rmse):
        return original, coef, b0, rmse
    kept = [j for j in range(len(features)) if coef_r[j] != 0.0]   # terms rounded to 0
    return [features[j] for j in kept], coef_r[kept], b0_r + 0.0, new_rmse


def _round_linear(fit: _Fit, fixed: dict, n_features: int) -> float:
    """Round the intercept and the coefficients not in ``fixed`` yet (``fixed`` gains
    the rounded ones); returns the residual sum of squares."""
    coef, b0, rss = fit.solve(fixed)
    for which in ["b0", *range(n_features)]:
        if which in fixed:
            continue
        value = b0 if which == "b0" else float(coef[which])
        for candidate in roundings(value, zero=True):
            _, _, trial = fit.solve({**fixed, which: candidate})
            if not fit.worse(trial, rss):
                fixed[which], rss = candidate, trial
                break
    return rss


def _round_inner(features, fit: _Fit, fixed: dict, rss: float, variables, X, safe):
    """The inner constants of ``features`` rounded one at a time (see the module)."""
    features = list(features)
    for j in range(len(features)):
        k = 0
        while k < len(paths := _constant_paths(features[j])):
            path, value = paths[k]
            k += 1
            for candidate in roundings(value):
                tree = _with_constant(features[j], path, candidate)
                if safe is not None and not safe(tree):
                    continue
                with np.errstate(all="ignore"):
                    col = evaluate_blocks([tree], variables, X)[:, 0]
                if not np.all(np.isfinite(col)):
                    continue
                trial_fit = fit.with_column(j, col)
                _, _, trial = trial_fit.solve(fixed)
                if not fit.worse(trial, rss):
                    features[j], fit, rss = tree, trial_fit, trial
                    # a unit scale taken out (1*a is a): the next constant moved up
                    k -= len(_constant_paths(tree)) < len(paths)
                    break
    return features, fit, rss
