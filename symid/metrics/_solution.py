"""SRBench's solution criteria: symbolic solution, accuracy solution, and the metrics of a model.

La Cava et al. (2021) count a model ``m`` as a *symbolic solution* of a problem with
true model ``t`` when its test R^2 exceeds 0.5 and, after simplification, ``t - m``
is a constant or ``m / t`` is a non-zero constant; an *accuracy solution* is a model
with test R^2 > 0.999.
"""

from __future__ import annotations

import numbers
import time

import numpy as np
import sympy
from sklearn.metrics import r2_score

from symid.expr import LinearModel
from symid.metrics._bounded import call_bounded, can_start_children
from symid.metrics._sympy_tools import (
    evaluate_numeric_subtrees,
    expression_size,
    has_big_power,
    is_constant,
    round_numbers,
    to_sympy,
    zero_debris,
)

R2_SYMBOLIC = 0.5
"""Test R^2 a model must exceed before its structure is checked (SRBench)."""
R2_ACCURACY = 0.999
"""Test R^2 of an accuracy solution (SRBench)."""

_PROBE_POINTS = 48
_PROBE_RTOL = 1e-6
_PROBE_MIN_VALID = 8
_POWER_LIMIT = 12


def accuracy_solution(r2) -> bool:
    """Whether a test R^2 makes an *accuracy solution*: ``r2 > 0.999`` (SRBench).

    Parameters
    ----------
    r2 : float
        Coefficient of determination on the test set (NaN is not a solution).

    Returns
    -------
    bool

    Examples
    --------
    >>> accuracy_solution(0.9995), accuracy_solution(0.999)
    (True, False)
    """
    return bool(float(r2) > R2_ACCURACY)


def symbolic_solution(model, truth, r2, *, digits: int = 3, zero_tol: float = 1e-6,
                      variables=None, max_size: int = 400,
                      timeout: float | None = 5.0, nonnegative=(), positive=()) -> bool:
    """Whether ``model`` is a *symbolic solution* of the problem whose true model is ``truth``.

    The SRBench criterion (La Cava et al., 2021): the test R^2 exceeds 0.5 and,
    after simplification, ``model - truth`` is a constant or ``model / truth`` is a
    non-zero, finite constant.  "Constant" means: no free symbols.

    Parameters
    ----------
    model : sympy.Expr, str, LinearModel or fitted symid estimator
        The found model.  Symbols are matched with the truth's by name.
    truth : sympy.Expr or str
        The true model, e.g. ``"x + 0.05*vf*cos(phi)"``; text is read by symid's
        expression parser (never evaluated): numbers, ``+ - * / **``, the functions
        ``sin cos tan exp log ln sqrt tanh sinh cosh asin acos atan arcsin arccos
        arctan Abs abs sign square cube Piecewise``, the constants ``pi`` and ``E``;
        every other name is a variable.  Variables of the model absent from the
        truth are allowed: unless they cancel, they make the model not a solution.
    r2 : float
        The model's test R^2; at most 0.5 means not a solution, whatever the
        structure.
    digits : int, default=3
        Significant digits every number of both expressions is rounded to.
    zero_tol : float, default=1e-6
        A Float of the model whose magnitude is at most ``zero_tol`` times the
        model's largest Float is set to zero first (least-squares debris such
        as ``3e-12``).
    variables : sequence of str, optional
        Names that are variables when the text is parsed, needed only for a
        variable named like a constant (``E``, ``pi``).  The model's own symbol
        names are variables of the truth anyway.
    max_size : int, default=400
        Node budget (:func:`expression_size` of model plus truth) for the
        symbolic simplification stages; a larger pair is decided by the cheap
        stages only and is otherwise not a solution.
    timeout : float or None, default=5.0
        Wall-clock seconds for the whole decision; an undecided model is not a
        solution.  The symbolic stages run in a child process that is killed when
        the time is up (or when it grows by 4 GiB), so the caller's process is never
        interrupted.  ``None``, or a daemonic process (which may not start
        children), runs them in this process, bounded by ``max_size`` alone.
    nonnegative : iterable of str, optional
        Variables that are never negative on the problem's domain (a Feynman
        variable drawn from ``[1, 5]``): their symbols are declared nonnegative, so
        ``sqrt(Abs(a))*sqrt(Abs(b))`` equals ``sqrt(a*b)`` there, and they are probed
        at positive values only.  The default, none, is SRBench's real symbols.
    positive : iterable of str, optional
        Variables that are positive on the problem's domain (drawn from ``[1, 5]``):
        declared positive, which is what lets ``sqrt(a/m**2)`` be ``sqrt(a)/m``; probed
        at positive values only.

    Returns
    -------
    bool

    Raises
    ------
    ValueError
        If a string does not parse or uses a construct outside the parser's allow-list
        (the message quotes it and names the offending part), or a setting is invalid.

    Notes
    -----
    How the decision is made, cheapest first:

    1. *Normalise.*  Every symbol becomes real (matching is by name).  Sub-terms
       without symbols (``sqrt(2)``, ``pi/4``) become numbers.  In the model, each
       Float ``f`` with ``|f| <= zero_tol * max|Float|`` becomes 0.  Then every
       number of both expressions (Floats, Rationals, ``pi``; integers of more
       than ``digits`` digits) is rounded to ``digits`` significant digits and
       made an exact Rational, so ``1.0000000002*x - x`` cancels to zero
       (SRBench rounds the model's constants too, to 6 decimals).  When that fails
       and the truth's numbers are all exact rationals, stages 2-6 run again against
       the unrounded truth: the rounded model ``1/(2.25/(x + 1.5) - 0.5)`` is
       ``1 + x/(1 - x/3)``, whose ``1/3`` rounded to 0.333 it would not match.
    2. *Scale.*  For the ratio test the model is divided by its ratio to the truth,
       estimated numerically, *before* rounding: rounding ``1.2345*x +
       0.061725*y`` coefficient by coefficient would break an exact factor
       1.2345 of ``x + 0.05*y``.
    3. *Probe.*  Both expressions are evaluated at 48 random points (in
       [-3, 3], or in [0.1, 3] if too few values are finite and real).  If the
       difference and the ratio both vary by more than ``1e-6`` relative to the
       largest term, the model is not a solution: no simplification is needed
       (simplification never changes values).  Nothing is *accepted* on
       numbers alone.
    4. *Automatic.*  SymPy's automatic evaluation of ``m - t`` and ``m / t``.
    5. *Cheap.*  ``expand`` of the difference, ``cancel`` of the ratio, then
       ``trigsimp`` of both; skipped when a sum is raised to an integer power
       above 12 (expansion explodes) or the pair exceeds ``max_size`` nodes.
    6. *Simplify.*  ``sympy.simplify`` of difference and ratio, same bounds.

    Stages 5-6 run in the child process of ``timeout``; stages 1-4 are cheap and
    run in this one.

    References
    ----------
    .. [1] W. La Cava et al., "Contemporary symbolic regression methods and their
       relative performance", NeurIPS Datasets and Benchmarks, 2021.

    Examples
    --------
    >>> symbolic_solution("1.0000000002*x + 0.0499999999*vf*cos(phi) + 3e-12",
    ...                   "x + 0.05*vf*cos(phi)", r2=0.9999)
    True
    >>> symbolic_solution("2*x + 0.1*vf*cos(phi) + 1", "x + 0.05*vf*cos(phi)", r2=0.99)
    False
    >>> symbolic_solution("x + 0.05*vf*cos(phi)", "x + 0.05*vf*cos(phi)", r2=0.3)
    False
    """
    digits, zero_tol, max_size = _check_settings(digits, zero_tol, max_size)
    end = _end_of(timeout)
    names = [str(v) for v in variables] if variables is not None else []
    m_raw = to_sympy(model, what="model", names=names)
    t_raw = to_sympy(truth, what="truth",
                     names=names + sorted(s.name for s in m_raw.free_symbols))
    if not float(r2) > R2_SYMBOLIC:
        return False
    m_raw, t_raw = (_declare_signs(e, nonnegative, positive) for e in (m_raw, t_raw))
    t = round_numbers(evaluate_numeric_subtrees(t_raw), digits)
    m0 = zero_debris(evaluate_numeric_subtrees(m_raw), zero_tol)
    m = round_numbers(m0, digits)
    symbols = sorted(m.free_symbols | t.free_symbols | m0.free_symbols, key=lambda s: s.name)
    if _decide(m, m0, t, symbols, digits, max_size, end):
        return True
    # the truth's exact rationals kept: 1/(1.5/(x + 1.5) - 0.5) is 1 + x/(1 - x/3), but
    # not 1 + x/(1 - 0.333 x)
    exact = evaluate_numeric_subtrees(t_raw)
    if exact == t or exact.atoms(sympy.Float):
        return False
    return _decide(m, m0, exact, symbols, digits, max_size, end)


def _declare_signs(expr, nonnegative, positive):
    """``expr`` with its symbols named in ``nonnegative`` made real and nonnegative, and
    those in ``positive`` real and positive."""
    plus = {str(n) for n in positive}
    wanted = {str(n) for n in nonnegative} | plus
    reps = {s: sympy.Symbol(s.name, real=True, **({"positive": True} if s.name in plus
                                                   else {"nonnegative": True}))
            for s in expr.free_symbols if s.name in wanted}
    return expr.xreplace(reps) if reps else expr


def _check_settings(digits, zero_tol, max_size):
    if isinstance(digits, bool) or not isinstance(digits, numbers.Integral) or digits < 1:
        raise ValueError(f"digits must be a positive int, got {digits!r}")
    zero_tol = float(zero_tol)
    if not 0.0 <= zero_tol < 1.0:
        raise ValueError(f"zero_tol must be in [0, 1), got {zero_tol!r}")
    if isinstance(max_size, bool) or not isinstance(max_size, numbers.Integral) or max_size < 1:
        raise ValueError(f"max_size must be a positive int, got {max_size!r}")
    return int(digits), zero_tol, int(max_size)


def _end_of(timeout) -> float | None:
    """The monotonic clock's time at which a decision's ``timeout`` is spent (None: never)."""
    if timeout is None:
        return None
    if not float(timeout) > 0.0:
        raise ValueError(f"timeout must be None or positive seconds, got {timeout!r}")
    return time.monotonic() + float(timeout)


def _decide(m, m0, t, symbols, digits, max_size, end: float | None) -> bool:
    """The staged decision of :func:`symbolic_solution` on normalised expressions."""
    want_diff = want_ratio = True
    m_scaled = m
    points = _probe_points(t, m, symbols)
    if points is not None:
        want_diff = _numerically_offset(m, t, symbols, points)
        factor = _ratio_estimate(m0, t, symbols, points)
        if factor is None:
            want_ratio = False
        else:
            m_scaled = round_numbers(_divide(m0, factor), digits)
            want_ratio = _numerically_scaled(m_scaled, t, symbols, points)
        if not (want_diff or want_ratio):
            return False
    if t == 0:
        want_ratio = False

    diff = m - t if want_diff else None
    ratio = m_scaled / t if want_ratio else None
    if diff is not None and is_constant(diff, nonzero=False):
        return True
    if ratio is not None and is_constant(ratio, nonzero=True):
        return True
    if (expression_size(m) + expression_size(t) > max_size
            or has_big_power(m, _POWER_LIMIT) or has_big_power(t, _POWER_LIMIT)):
        return False
    if end is None or not can_start_children():
        return simplified_constant(diff, ratio)
    left = end - time.monotonic()
    if left <= 0.0:
        return False
    outcome = call_bounded(simplified_constant, (diff, ratio), timeout=left)
    return bool(outcome.done and outcome.value)


def _trig_expand(e):
    return sympy.trigsimp(sympy.expand(e))


def _trig_cancel(e):
    return sympy.trigsimp(sympy.cancel(e))


_STAGES = ((False, sympy.expand), (True, sympy.cancel), (False, _trig_expand),
           (True, _trig_cancel), (False, sympy.simplify), (True, sympy.simplify))


def simplified_constant(diff, ratio) -> bool:
    """Stages 5-6 of :func:`symbolic_solution`: whether a transform makes the difference
    ``diff`` a constant or the ratio ``ratio`` a non-zero constant (``None``: not asked)."""
    for of_ratio, transform in _STAGES:
        expr = ratio if of_ratio else diff
        if expr is None:
            continue
        try:
            if is_constant(transform(expr), nonzero=of_ratio):
                return True
        except Exception:  # a SymPy failure leaves this stage undecided
            continue
    return False


def _divide(expr, factor: float):
    """``expr / factor`` with the factor taken into each top-level term."""
    f = sympy.Float(factor)
    return sympy.Add(*[term / f for term in sympy.Add.make_args(expr)])


# ------------------------------------------------------------------ numeric probe
def _terms(expr, symbols, points):
    """(values, magnitude of the largest term) of ``expr`` at each point; NaN where invalid."""
    terms = sympy.Add.make_args(expr)
    fn = sympy.lambdify(symbols, list(terms), modules="numpy")
    n = points.shape[1]
    with np.errstate(all="ignore"):
        raw = fn(*points)
    vals = np.empty((len(terms), n), dtype=complex)
    for i, v in enumerate(raw):
        vals[i] = np.broadcast_to(np.asarray(v, dtype=complex), (n,))
    real = np.abs(vals.imag) <= 1e-12 * (1.0 + np.abs(vals.real))
    vals = np.where(real & np.isfinite(vals), vals.real, np.nan)
    return vals.sum(axis=0), np.abs(vals).max(axis=0)


def _probe_points(t, m, symbols):
    """Random points where truth and model are finite and real, or None (too few of them)."""
    if not symbols:
        return None
    rng = np.random.default_rng(0)
    positive = np.array([bool(s.is_nonnegative) for s in symbols])[:, None]
    for low, high in ((-3.0, 3.0), (0.1, 3.0)):
        points = rng.uniform(low, high, size=(len(symbols), _PROBE_POINTS))
        points = np.where(positive, np.abs(points) + 0.1, points)  # nonnegative symbols
        try:
            tv, _ = _terms(t, symbols, points)
            mv, _ = _terms(m, symbols, points)
        except Exception:  # not numerically evaluable: no probe
            return None
        ok = np.isfinite(tv) & np.isfinite(mv)
        if ok.sum() >= _PROBE_MIN_VALID:
            return points[:, ok]
    return None


def _probe_values(m, t, symbols, points, nonzero_truth: bool):
    """``(mv, ms, tv, ts)`` of model and truth at the valid probe points (values and
    largest-term magnitudes; ``nonzero_truth``: only where ``t != 0``), or None when they
    cannot be evaluated or too few points are valid -- then the values decide nothing."""
    try:
        mv, ms = _terms(m, symbols, points)
        tv, ts = _terms(t, symbols, points)
    except Exception:  # not evaluable
        return None
    ok = np.isfinite(mv) & np.isfinite(tv)
    if nonzero_truth:
        ok &= np.abs(tv) > 0
    if ok.sum() < _PROBE_MIN_VALID:
        return None
    return mv[ok], ms[ok], tv[ok], ts[ok]


def _numerically_offset(m, t, symbols, points) -> bool:
    """Whether ``m - t`` may be constant: False only when the values say it is not."""
    probe = _probe_values(m, t, symbols, points, nonzero_truth=False)
    if probe is None:
        return True
    mv, ms, tv, ts = probe
    d = mv - tv
    tol = _PROBE_RTOL * float(np.max(ms + ts))
    return bool(np.max(np.abs(d - np.median(d))) <= tol)


def _ratio_estimate(m0, t, symbols, points) -> float | None:
    """The factor ``f`` of the least-squares fit ``m0 = f t + g`` over the points (the
    median of ``m0 / t`` when ``t`` is constant there), or None when it is zero or
    undefined.  Fitting an offset alongside keeps an offset of the model from being
    read as part of its scale, which rounding could then hide."""
    probe = _probe_values(m0, t, symbols, points, nonzero_truth=True)
    if probe is None:
        return 1.0
    mv, ms, tv, _ = probe
    if np.max(np.abs(mv)) <= _PROBE_RTOL * np.max(ms):
        return None                                   # the model is zero: the ratio is 0
    if np.ptp(tv) <= _PROBE_RTOL * np.max(np.abs(tv)):
        factor = float(np.median(mv / tv))
    else:
        design = np.column_stack([tv, np.ones_like(tv)])
        factor = float(np.linalg.lstsq(design, mv, rcond=None)[0][0])
    return factor if factor != 0.0 and np.isfinite(factor) else None


def _numerically_scaled(m, t, symbols, points) -> bool:
    """Whether ``m / t`` may be a non-zero constant: False only when the values say not."""
    probe = _probe_values(m, t, symbols, points, nonzero_truth=True)
    if probe is None:
        return True
    mv, ms, tv, ts = probe
    c = float(np.median(mv / tv))
    if c == 0.0 or not np.isfinite(c):
        return False
    residual = np.abs(mv - c * tv)
    return bool(np.max(residual) <= _PROBE_RTOL * float(np.max(ms + abs(c) * ts)))


# ------------------------------------------------------------------ metrics of a model
def solution_metrics(model, truth, X_test, y_test, *, variables=None, digits: int = 3,
                     zero_tol: float = 1e-6, max_size: int = 400,
                     timeout: float | None = 5.0) -> dict:
    """Test R^2, SRBench's two solution criteria and the size of a model.

    Parameters
    ----------
    model : fitted symid estimator, LinearModel, sympy.Expr or str
        An estimator predicts with ``predict``; an expression is evaluated with
        NumPy, its symbols taken from the columns of ``X_test`` by name.
    truth : sympy.Expr or str
        The true model (see :func:`symbolic_solution`).
    X_test : array-like of shape (n_samples, n_variables) or DataFrame
        Test inputs.
    y_test : array-like of shape (n_samples,)
        Test targets.
    variables : sequence of str, optional
        Column names of an array ``X_test`` (a DataFrame brings its own); needed
        to evaluate an expression on an array.
    digits, zero_tol, max_size, timeout
        Passed to :func:`symbolic_solution`.

    Returns
    -------
    dict
        ``r2`` (float; ``-inf`` when a prediction is not finite), ``symbolic``
        and ``accuracy`` (bool), ``size`` (int: ``complexity_`` of an estimator,
        ``complexity`` of a LinearModel, else :func:`expression_size`).

    Examples
    --------
    >>> import numpy as np
    >>> X = np.random.default_rng(0).uniform(-1, 1, size=(20, 3))
    >>> y = X[:, 0] + 0.05 * X[:, 1] * np.cos(X[:, 2])
    >>> out = solution_metrics("x + 0.05*vf*cos(phi) + 1e-14", "x + 0.05*vf*cos(phi)",
    ...                        X, y, variables=["x", "vf", "phi"])
    >>> out["symbolic"], out["accuracy"], out["size"]
    (True, True, 8)
    """
    names = _column_names(X_test, variables)
    expr = to_sympy(model, what="model", names=names or [])
    y_test = np.asarray(y_test, dtype=float).reshape(-1)
    y_pred = _predictions(model, expr, X_test, names)
    if y_pred.shape != y_test.shape:
        raise ValueError(f"the model predicts {y_pred.shape[0]} values for "
                         f"{y_test.shape[0]} targets")
    r2 = float(r2_score(y_test, y_pred)) if np.all(np.isfinite(y_pred)) else float("-inf")
    symbolic = symbolic_solution(expr, truth, r2, digits=digits, zero_tol=zero_tol,
                                 variables=names, max_size=max_size, timeout=timeout)
    return {"r2": r2, "symbolic": symbolic, "accuracy": accuracy_solution(r2),
            "size": _size(model, expr)}


def _column_names(X, variables):
    if hasattr(X, "columns"):
        return [str(c) for c in X.columns]
    return [str(v) for v in variables] if variables is not None else None


def _predictions(model, expr, X, names) -> np.ndarray:
    if hasattr(model, "predict") and callable(model.predict):
        return np.asarray(model.predict(X), dtype=float).reshape(-1)
    values = np.asarray(X.to_numpy() if hasattr(X, "to_numpy") else X, dtype=float)
    if values.ndim != 2:
        raise ValueError(f"X_test must be 2-D, got shape {values.shape}")
    if names is None:
        raise ValueError("to evaluate an expression on an array, give the column names "
                         "in variables= (or pass a DataFrame)")
    if len(names) != values.shape[1]:
        raise ValueError(f"{len(names)} variable names for {values.shape[1]} columns")
    column = {n: values[:, i] for i, n in enumerate(names)}
    symbols = sorted(expr.free_symbols, key=lambda s: s.name)
    missing = [s.name for s in symbols if s.name not in column]
    if missing:
        raise ValueError(f"the model's variable(s) {missing} are not columns of X_test "
                         f"({names})")
    if expr.has(sympy.S.NaN, sympy.S.ComplexInfinity, sympy.S.Infinity,
                sympy.S.NegativeInfinity):
        return np.full(values.shape[0], np.nan)
    fn = sympy.lambdify(symbols, expr, modules="numpy")
    with np.errstate(all="ignore"):
        out = fn(*[column[s.name] for s in symbols])
    return np.broadcast_to(np.asarray(out, dtype=float), (values.shape[0],)).copy()


def _size(model, expr) -> int:
    if hasattr(model, "complexity_"):
        return int(model.complexity_)
    if isinstance(model, LinearModel):
        return int(model.complexity)
    return expression_size(expr)
