"""Honest printing: a model's printed equation evaluates to its predictions.

A fitted :class:`~symid.expr.LinearModel` knows its training rows, so at fit time
:func:`plan_printing` measures, on those rows, the target's range and the largest
contribution ``max |b_i F_i(x)|`` of every term, and chooses

1. the terms the printed form may leave out: the smallest ones, as long as their
   contributions add up to at most half the tolerance (``1e-5`` of the target's range);
2. the significant digits of the printed numbers: from 6 up to 17, the fewest for
   which the printed text, read back with :func:`~symid.expr.parse_sympy` (never
   evaluated as code), matches ``predict`` on every training row within the tolerance
   (on more than :data:`N_CHECK` rows: on that many evenly spaced ones plus the rows
   where a term or the prediction is extreme).

The choice (the *printing plan*) is a small JSON-ready dict kept on the model and in
its file, so a loaded model prints the same without its data.  A model without a plan
(built by hand) never leaves out a term whose coefficient is nonzero.
"""

from __future__ import annotations

import numpy as np
import sympy

from symid.expr._io import get_number
from symid.expr._parse import parse_sympy

TOLERANCE = 1e-5
"""Largest printing error allowed, as a fraction of the target's range on the training rows."""
FIRST_DIGITS = 6
"""Significant digits printed when they carry the model closely enough."""
MAX_DIGITS = 17
"""Most significant digits printed (enough for any float64)."""
RESOLUTION = 1e-12
"""Floor of the tolerance, as a fraction of the model's magnitude: float arithmetic in a
different order (SymPy's against the compiled evaluator) differs by this much."""
N_CHECK = 20_000
"""Most rows (plus the extreme ones) on which a plan checks the printed text: a fit on a
million rows does not spend its time budget printing."""
PLAN_KEYS = ("target_range", "tolerance", "term_scales", "omit", "digits", "debris",
             "verified")


def plan_printing(model, X, y=None, tolerance: float = TOLERANCE,
                  lazy: bool = False) -> dict | None:
    """Choose and attach ``model.printing``: omitted terms and digits, checked on ``X``.

    Parameters
    ----------
    model : LinearModel
        The model; its ``printing`` attribute is set to the plan.
    X : array-like of shape (n_samples, n_variables)
        The training rows.  The tolerance is ``tolerance`` times the target's range
        there (its largest magnitude for a constant target), and at least ``1e-12``
        times the model's magnitude (the resolution of float arithmetic).
    y : array-like of shape (n_samples,), optional
        The training target, whose range sets the tolerance (``predict(X)`` if omitted).
    tolerance : float, default=1e-5
        Allowed printing error as a fraction of the target's range.
    lazy : bool, default=False
        Keep references to ``X`` and ``y`` and choose the plan when ``model.printing``
        is first used (for the many candidate models of a fit, most never printed).

    Returns
    -------
    dict or None
        The plan (also in ``model.printing``; None when ``lazy``).  ``verified`` is
        False only when even 17 digits and every term do not reproduce ``predict``
        (a model that SymPy's plain mathematics cannot carry, e.g. one that overflows).
    """
    X = model._as_matrix(X)
    if lazy:
        model._plan_rows = (X, y)
        return None
    pred = model.predict(X)
    ref = pred if y is None else np.asarray(y, dtype=float).reshape(-1)
    ref = ref[np.isfinite(ref)]
    span = float(np.ptp(ref)) if ref.size else 0.0
    size = span if span > 0 else float(np.max(np.abs(ref), initial=0.0)) or 1.0
    terms = _term_values(model, X)
    scales = _term_scales(terms)
    tol = max(tolerance * size, RESOLUTION * _magnitude(model, pred, scales))
    base = {"target_range": span, "tolerance": tol, "term_scales": scales}
    greedy = _omissible(scales, 0.5 * tol)
    rows = check_rows(terms, pred)
    X, pred = X[rows], pred[rows]
    for omit in dict.fromkeys((tuple(greedy), ())):
        for digits in range(FIRST_DIGITS, MAX_DIGITS + 1):
            for debris in (True, False):
                model.printing = {**base, "omit": list(omit), "digits": digits,
                                  "debris": debris, "verified": True}
                if printing_error(model, X, pred) <= tol:
                    return model.printing
    model.printing = {**base, "omit": [], "digits": MAX_DIGITS, "debris": False,
                      "verified": False}
    return model.printing


def _magnitude(model, pred: np.ndarray, scales: list[float]) -> float:
    """Largest of ``|predict|``, ``|b0|`` and the term scales (finite ones)."""
    values = np.abs(np.concatenate([[model.intercept], scales, pred]))
    values = values[np.isfinite(values)]
    return float(values.max()) if values.size else 0.0


def _term_values(model, X: np.ndarray) -> np.ndarray:
    """``|b_i F_i(x)|`` of shape (n_samples, n_features)."""
    if not model.n_features or X.shape[0] == 0:
        return np.zeros((X.shape[0], model.n_features))
    with np.errstate(all="ignore"):
        return np.abs(model.feature_values(X) * model.coefficients)


def _term_scales(terms: np.ndarray) -> list[float]:
    """``max |b_i F_i(x)|`` over the rows, per feature (inf where not finite)."""
    if terms.size == 0:
        return [0.0] * terms.shape[1]
    scales = np.max(terms, axis=0)
    return [float(s) if np.isfinite(s) else float("inf") for s in scales]


def check_rows(terms: np.ndarray, pred: np.ndarray, n_check: int = N_CHECK) -> np.ndarray:
    """Rows on which the printed text is checked: all of them up to ``n_check``; beyond,
    ``n_check`` evenly spaced rows plus those where a term or the prediction is largest
    or smallest (where rounding a coefficient errs most), so the check costs the same at
    any data size."""
    n = len(pred)
    if n <= n_check:
        return np.arange(n)
    with np.errstate(invalid="ignore"):
        safe = np.where(np.isfinite(terms), terms, -np.inf)
        finite = np.where(np.isfinite(pred), pred, 0.0)
    extremes = [np.argmax(safe, axis=0), [np.argmax(finite), np.argmin(finite)],
                np.flatnonzero(~np.isfinite(pred))[:n_check]]
    spaced = np.linspace(0, n - 1, n_check).astype(np.int64)
    return np.unique(np.concatenate([spaced, *map(np.asarray, extremes)]).astype(np.int64))


def _omissible(scales: list[float], budget: float) -> list[int]:
    """The smallest terms whose contributions add up to at most ``budget``."""
    omit, total = [], 0.0
    for i in sorted(range(len(scales)), key=lambda k: scales[k]):
        if total + scales[i] > budget:
            break
        total += scales[i]
        omit.append(i)
    return sorted(omit)


def printing_error(model, X: np.ndarray, pred: np.ndarray | None = None,
                   precision: int = FIRST_DIGITS) -> float:
    """Largest ``|printed - predict|`` over the rows where ``predict`` is finite.

    The printed right-hand side is read back with :func:`~symid.expr.parse_sympy`
    (parsed, never evaluated as code) and computed numerically; ``inf`` when it is
    not finite where ``predict`` is.
    """
    X = model._as_matrix(X)
    pred = model.predict(X) if pred is None else pred
    expr = parse_sympy(model.to_string(precision=precision, lhs=False), model.variables)
    return evaluation_error(expr, model.variables, X, pred)


def evaluation_error(expr: sympy.Expr, variables, X: np.ndarray, pred: np.ndarray) -> float:
    """Largest ``|expr(X) - pred|`` over the rows where ``pred`` is finite."""
    symbols = {s.name: s for s in expr.free_symbols}
    args = [symbols.get(v, sympy.Symbol(v, real=True)) for v in variables]
    fn = sympy.lambdify(args, expr, "numpy")
    with np.errstate(all="ignore"):
        values = np.broadcast_to(np.asarray(fn(*X.T), dtype=float), pred.shape)
        ok = np.isfinite(pred)
        if not ok.any():
            return 0.0
        err = np.abs(values[ok] - pred[ok])
    return float(np.max(err)) if np.all(np.isfinite(err)) else float("inf")


def print_digits(plan: dict | None, precision: int) -> int:
    """Digits printed for a requested ``precision``: more when the plan needs them."""
    if plan and plan["digits"] > FIRST_DIGITS:
        return max(precision, plan["digits"])
    return precision


def check_plan(plan, n_features: int, where: str = "") -> dict | None:
    """A printing plan read from a file, checked; errors name the key."""
    if plan is None:
        return None
    where = f"{where}printing."
    if not isinstance(plan, dict):
        raise ValueError(f"{where.rstrip('.')} must be an object, got {plan!r}")
    unknown = sorted(set(plan) - set(PLAN_KEYS))
    if unknown:
        raise ValueError(f"{where.rstrip('.')} has unknown key(s) {unknown}")
    scales = _scales(plan.get("term_scales"), where)
    if len(scales) != n_features:
        raise ValueError(f"{where}term_scales has {len(scales)} number(s) for "
                         f"{n_features} feature(s)")
    out = {"target_range": get_number(plan, "target_range", where),
           "tolerance": get_number(plan, "tolerance", where), "term_scales": scales}
    omit = plan.get("omit", [])
    if not isinstance(omit, list) or not all(
            isinstance(i, int) and not isinstance(i, bool) and 0 <= i < n_features
            for i in omit):
        raise ValueError(f"{where}omit must be a list of feature indices below "
                         f"{n_features}, got {omit!r}")
    digits = plan.get("digits", FIRST_DIGITS)
    if isinstance(digits, bool) or not isinstance(digits, int) or not 1 <= digits <= MAX_DIGITS:
        raise ValueError(f"{where}digits must be an integer from 1 to {MAX_DIGITS}, "
                         f"got {digits!r}")
    for key in ("debris", "verified"):
        if not isinstance(plan.get(key, True), bool):
            raise ValueError(f"{where}{key} must be true or false, got {plan[key]!r}")
    out.update(omit=sorted(set(omit)), digits=digits, debris=plan.get("debris", True),
               verified=plan.get("verified", True))
    return out


def _scales(values, where: str) -> list[float]:
    """Term scales from a file: non-negative numbers or ``"inf"``."""
    def ok(v):
        return v == "inf" or (isinstance(v, int | float) and not isinstance(v, bool)
                              and np.isfinite(v) and v >= 0)
    if not isinstance(values, list) or not all(ok(v) for v in values):
        raise ValueError(f"{where}term_scales must be a list of non-negative numbers "
                         f"(or \"inf\"), got {values!r}")
    return [float(v) for v in values]


def plan_to_json(plan: dict | None) -> dict | None:
    """The plan with infinite term scales written as ``"inf"`` (JSON has no infinity)."""
    if plan is None:
        return None
    return {**plan, "term_scales": [s if np.isfinite(s) else "inf"
                                    for s in plan["term_scales"]]}
